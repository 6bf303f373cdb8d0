//! The stratigraphy of a continuum pile: the static pile recorded as it is built
//! (docs/model.md). Where `h` grows, the material laid down carries the surface
//! composition `phi1` of that moment; where it falls (amplification), material is removed
//! from the top of the record.

/// One layer of a column's record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    pub thickness: f64,
    /// Fraction of small grains, `phi1`.
    pub phi1: f64,
}

/// The record of every column, bottom layer first.
///
/// Consecutive deposits whose composition differs by at most `tolerance` are merged into one
/// layer (of their thickness-weighted mean composition), so that the storage of a long run
/// grows with the number of composition changes, not with the number of time steps. The top
/// layer of each column is kept apart, in a flat array, so that the deposit of every step
/// (most often merged into it) touches no list.
#[derive(Clone, Debug, PartialEq)]
pub struct Deposit {
    /// The layers of each column below its top layer, bottom first.
    below: Vec<Vec<Layer>>,
    /// The top layer of each column (thickness 0: an empty column).
    top: Vec<Layer>,
    tolerance: f64,
}

const NONE: Layer = Layer {
    thickness: 0.0,
    phi1: 0.0,
};

impl Deposit {
    /// An empty record of `cells` columns.
    pub fn new(cells: usize, tolerance: f64) -> Self {
        Deposit {
            below: vec![Vec::new(); cells],
            top: vec![NONE; cells],
            tolerance,
        }
    }

    /// The record of a raster laid out as `deposit.npy` is (row-major `[rows, cells]`, row 0
    /// the bottom, `phi1` per row of height `dz`, NaN where there is no deposit); each column
    /// is read up to its first NaN.
    pub fn from_raster(rows: usize, cells: usize, phi1: &[f32], dz: f64, tolerance: f64) -> Self {
        let mut deposit = Deposit::new(cells, tolerance);
        for i in 0..cells {
            for z in 0..rows {
                let p = phi1[z * cells + i];
                if p.is_nan() {
                    break;
                }
                deposit.lay(i, dz, f64::from(p));
            }
        }
        deposit
    }

    /// The layers of column `i`, bottom first.
    pub fn layers(&self, i: usize) -> impl Iterator<Item = Layer> + '_ {
        let top = self.top[i];
        self.below[i]
            .iter()
            .copied()
            .chain((top.thickness > 0.0).then_some(top))
    }

    /// Number of layers stored.
    pub fn layer_count(&self) -> usize {
        let tops = self.top.iter().filter(|l| l.thickness > 0.0).count();
        self.below.iter().map(Vec::len).sum::<usize>() + tops
    }

    /// Thickness recorded in column `i`.
    pub fn thickness(&self, i: usize) -> f64 {
        self.layers(i).map(|l| l.thickness).sum()
    }

    /// Lays down `dz > 0` of composition `phi1` on column `i`.
    #[inline]
    pub fn lay(&mut self, i: usize, dz: f64, phi1: f64) {
        let top = &mut self.top[i];
        if top.thickness > 0.0 && (top.phi1 - phi1).abs() <= self.tolerance {
            let total = top.thickness + dz;
            top.phi1 += (phi1 - top.phi1) * (dz / total);
            top.thickness = total;
        } else {
            if top.thickness > 0.0 {
                self.below[i].push(*top);
            }
            *top = Layer {
                thickness: dz,
                phi1,
            };
        }
    }

    /// Removes `dz > 0` from the top of column `i` (at most what it holds).
    #[inline]
    pub fn erode(&mut self, i: usize, mut dz: f64) {
        loop {
            let top = &mut self.top[i];
            if top.thickness > dz {
                top.thickness -= dz;
                return;
            }
            dz -= top.thickness;
            *top = self.below[i].pop().unwrap_or(NONE);
            if top.thickness == 0.0 {
                return;
            }
        }
    }

    /// The record as a raster of `rows` rows of height `dz` (row 0 the bottom), row-major
    /// `[rows, cells]`: each entry the mean `phi1` of the deposit over the part of its row
    /// that is deposit, NaN where less than half the row is.
    pub fn raster(&self, dz: f64, rows: usize) -> Vec<f32> {
        let cells = self.top.len();
        let mut out = vec![f32::NAN; rows * cells];
        for i in 0..cells {
            let mut base = 0.0;
            let mut row = 0;
            let (mut covered, mut sum) = (0.0, 0.0);
            for layer in self.layers(i) {
                let top = base + layer.thickness;
                while row < rows {
                    let row_top = (row + 1) as f64 * dz;
                    let upto = top.min(row_top);
                    let bottom = base.max(row as f64 * dz);
                    if upto > bottom {
                        covered += upto - bottom;
                        sum += (upto - bottom) * layer.phi1;
                    }
                    if top < row_top {
                        break; // the next layer continues this row
                    }
                    if covered >= 0.5 * dz {
                        out[row * cells + i] = (sum / covered) as f32;
                    }
                    (covered, sum) = (0.0, 0.0);
                    row += 1;
                }
                base = top;
            }
            if row < rows && covered >= 0.5 * dz {
                out[row * cells + i] = (sum / covered) as f32;
            }
        }
        out
    }

    /// Rows of height `dz` that cover the thickest column.
    pub fn rows(&self, dz: f64) -> usize {
        let top = (0..self.top.len())
            .map(|i| self.thickness(i))
            .fold(0.0, f64::max);
        (top / dz).ceil() as usize
    }

    /// Cells of the record.
    pub fn cells(&self) -> usize {
        self.top.len()
    }
}
