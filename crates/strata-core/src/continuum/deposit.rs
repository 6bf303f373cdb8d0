//! The stratigraphy of a continuum pile: the static pile recorded as it is built
//! (docs/model.md). Where `h` grows, the material laid down carries the surface
//! composition `phi1` of that moment; where it falls (amplification), material is removed
//! from the top of the record.

/// One layer of a column's record.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
/// layer of each column is kept apart, in two flat arrays (thickness, composition), so that
/// the deposit of every step, most often merged into it or taken from it, touches no list
/// and is recorded for all columns at once ([`Deposit::record_step`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Deposit {
    /// The layers of each column below its top layer, bottom first.
    below: Vec<Vec<Layer>>,
    /// The thickness of the top layer of each column (0: an empty column).
    top_thickness: Vec<f64>,
    /// The composition `phi1` of the top layer of each column.
    top_phi1: Vec<f64>,
    tolerance: f64,
}

const NONE: Layer = Layer {
    thickness: 0.0,
    phi1: 0.0,
};

sweep_kernel! {
    /// The cases of [`Deposit::lay`] and [`Deposit::erode`] that change the top layer only,
    /// for the columns `0..m` whose height changes by `dh_i = -dt (Gamma_1 + Gamma_2)`:
    /// merging a deposit into a top layer of its composition, or taking off less than the
    /// top layer holds, with the same operations as those two. Every other column (a new
    /// layer, or erosion through the top layer) is left as it was, and flagged: bit `i % 32`
    /// of `rest[i / 32]`. Free of branches, so that it vectorizes; a free function, so that
    /// its slices are known not to overlap.
    #[inline(never)]
    fn record_top(
        tolerance: f64,
        dt: f64,
        gamma: [&[f64]; 2],
        phi1: &[f64],
        top_thickness: &mut [f64],
        top_phi1: &mut [f64],
        rest: &mut [u32],
    ) {
        let [gamma1, gamma2] = gamma;
        let columns = gamma1
            .chunks(32)
            .zip(gamma2.chunks(32))
            .zip(phi1.chunks(32))
            .zip(top_thickness.chunks_mut(32).zip(top_phi1.chunks_mut(32)));
        for (word, (((gamma1, gamma2), phi1), (thickness, composition))) in
            rest.iter_mut().zip(columns)
        {
            let n = gamma1.len();
            let (gamma2, phi1) = (&gamma2[..n], &phi1[..n]);
            let (thickness, composition) = (&mut thickness[..n], &mut composition[..n]);
            let mut flags = 0;
            for i in 0..n {
                let dh = -dt * (gamma1[i] + gamma2[i]);
                let (top, top_phi1, laid) = (thickness[i], composition[i], phi1[i]);
                // Deposit::lay, merged into the top layer.
                let merge = (dh > 0.0) & (top > 0.0) & ((top_phi1 - laid).abs() <= tolerance);
                let total = top + dh;
                let merged = top_phi1 + (laid - top_phi1) * (dh / total);
                // Deposit::erode, within the top layer.
                let dz = -dh;
                let thin = (dh < 0.0) & (top > dz);
                // Selects of values computed beforehand (a chain of `if`s would be a branch).
                let eroded = if thin { top - dz } else { top };
                thickness[i] = if merge { total } else { eroded };
                composition[i] = if merge { merged } else { top_phi1 };
                let rest = ((dh > 0.0) & !merge) | ((dh < 0.0) & !thin);
                flags |= u32::from(rest) << i;
            }
            *word = flags;
        }
    }
}

impl Deposit {
    /// An empty record of `cells` columns.
    /// Whether the record is one of `cells` columns.
    pub(super) fn fits(&self, cells: usize) -> bool {
        self.below.len() == cells
            && self.top_thickness.len() == cells
            && self.top_phi1.len() == cells
    }

    pub fn new(cells: usize, tolerance: f64) -> Self {
        Deposit {
            below: vec![Vec::new(); cells],
            top_thickness: vec![0.0; cells],
            top_phi1: vec![0.0; cells],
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
        let top = self.top(i);
        self.below[i]
            .iter()
            .copied()
            .chain((top.thickness > 0.0).then_some(top))
    }

    /// Number of layers stored.
    pub fn layer_count(&self) -> usize {
        let tops = self.top_thickness.iter().filter(|&&t| t > 0.0).count();
        self.below.iter().map(Vec::len).sum::<usize>() + tops
    }

    /// Thickness recorded in column `i`.
    pub fn thickness(&self, i: usize) -> f64 {
        self.layers(i).map(|l| l.thickness).sum()
    }

    /// The top layer of column `i`.
    fn top(&self, i: usize) -> Layer {
        Layer {
            thickness: self.top_thickness[i],
            phi1: self.top_phi1[i],
        }
    }

    fn set_top(&mut self, i: usize, layer: Layer) {
        self.top_thickness[i] = layer.thickness;
        self.top_phi1[i] = layer.phi1;
    }

    /// Lays down `dz > 0` of composition `phi1` on column `i`.
    #[inline]
    pub fn lay(&mut self, i: usize, dz: f64, phi1: f64) {
        let top = self.top(i);
        if top.thickness > 0.0 && (top.phi1 - phi1).abs() <= self.tolerance {
            let total = top.thickness + dz;
            self.top_phi1[i] += (phi1 - top.phi1) * (dz / total);
            self.top_thickness[i] = total;
        } else {
            if top.thickness > 0.0 {
                self.below[i].push(top);
            }
            self.set_top(
                i,
                Layer {
                    thickness: dz,
                    phi1,
                },
            );
        }
    }

    /// Removes `dz > 0` from the top of column `i` (at most what it holds).
    #[inline]
    pub fn erode(&mut self, i: usize, mut dz: f64) {
        loop {
            let top = self.top_thickness[i];
            if top > dz {
                self.top_thickness[i] = top - dz;
                return;
            }
            dz -= top;
            let next = self.below[i].pop().unwrap_or(NONE);
            self.set_top(i, next);
            if next.thickness == 0.0 {
                return;
            }
        }
    }

    /// Records the step of the columns `0..phi1.len()` whose height changes by
    /// `-dt (Gamma_1 + Gamma_2)` with the laid composition `phi1`, as [`Deposit::lay`] and
    /// [`Deposit::erode`] do: first, for all columns at once, where the top layer alone
    /// changes, then those two column by column for the rest (a new layer, erosion through
    /// the top layer). `rest` is scratch, a word per 32 columns.
    pub(crate) fn record_step(
        &mut self,
        dt: f64,
        [gamma1, gamma2]: [&[f64]; 2],
        phi1: &[f64],
        rest: &mut [u32],
    ) {
        let m = phi1.len();
        let rest = &mut rest[..m.div_ceil(32)];
        record_top(
            self.tolerance,
            dt,
            [&gamma1[..m], &gamma2[..m]],
            phi1,
            &mut self.top_thickness,
            &mut self.top_phi1,
            rest,
        );
        for (word, &flags) in rest.iter().enumerate() {
            let mut flags = flags;
            while flags != 0 {
                let i = word * 32 + flags.trailing_zeros() as usize;
                flags &= flags - 1;
                let dh = -dt * (gamma1[i] + gamma2[i]);
                if dh > 0.0 {
                    self.lay(i, dh, phi1[i]);
                } else {
                    self.erode(i, -dh);
                }
            }
        }
    }

    /// The record as a raster of `rows` rows of height `dz` (row 0 the bottom), row-major
    /// `[rows, cells]`: each entry the mean `phi1` of the deposit over the part of its row
    /// that is deposit, NaN where less than half the row is.
    pub fn raster(&self, dz: f64, rows: usize) -> Vec<f32> {
        let cells = self.cells();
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
        let top = (0..self.cells())
            .map(|i| self.thickness(i))
            .fold(0.0, f64::max);
        (top / dz).ceil() as usize
    }

    /// Cells of the record.
    pub fn cells(&self) -> usize {
        self.top_thickness.len()
    }
}
