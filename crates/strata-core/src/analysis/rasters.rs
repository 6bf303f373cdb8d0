//! Piles and deposits read back from their arrays (`pile.npy`, `deposit.npy`, an array
//! from Python), refused with the reason where they hold none.

use super::*;

/// Why an array read back (`pile.npy`, `deposit.npy`, an array from Python) holds no pile
/// to measure: the analysis of nothing would read "mixed", as if that were a finding.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RasterError {
    #[error("the pile is empty: no grains")]
    NoGrains,
    /// Codes above `K + 1`; `at_most` where `K` was not given but read off the raster, as
    /// many species as a pile may hold.
    #[error(
        "{} outside the {species} species{} (0 empty, 1..K species, K+1 substrate)",
        codes(*.low, *.high),
        if *.at_most { " a pile may hold" } else { "" }
    )]
    Codes {
        low: u8,
        high: u8,
        species: usize,
        at_most: bool,
    },
    #[error("the deposit holds no finite value")]
    NoDeposit,
    /// Grains or deposit only above an empty bottom row, which reads as nothing.
    #[error(
        "nothing rests on row 0, the bottom: each column is read from row 0 up to its first \
         {until} (is the array upside down?)"
    )]
    Floating { until: &'static str },
}

/// "code 9 lies", "codes 7..9 lie".
pub(super) fn codes(low: u8, high: u8) -> String {
    if low == high {
        format!("code {low} lies")
    } else {
        format!("codes {low}..{high} lie")
    }
}

/// A `pile.npy` raster (row-major `[rows, columns]`, row 0 the bottom) as the pile of a run
/// of `species` species, or with none given (a raster alone) of as many as its largest code
/// says ([`Pile::species_in`]); refused where it holds a code no cell has or no grain.
pub fn pile_of_raster(
    rows: usize,
    columns: usize,
    cells: &[u8],
    species: Option<usize>,
) -> Result<Pile, RasterError> {
    let k = species.unwrap_or_else(|| Pile::species_in(cells));
    let outside = cells.iter().copied().filter(|&c| usize::from(c) > k + 1);
    if let Some((low, high)) = outside.fold(None, |range: Option<(u8, u8)>, c| {
        Some(range.map_or((c, c), |(a, b)| (a.min(c), b.max(c))))
    }) {
        return Err(RasterError::Codes {
            low,
            high,
            species: k,
            at_most: species.is_none(),
        });
    }
    if !cells.iter().any(|&c| c >= 1 && usize::from(c) <= k) {
        return Err(RasterError::NoGrains);
    }
    let pile = Pile::from_raster(rows, columns, cells, k);
    if pile.census()[1..=k].iter().all(|&n| n == 0) {
        return Err(RasterError::Floating {
            until: "empty cell (0)",
        });
    }
    Ok(pile)
}

/// A `deposit.npy` raster (row-major `[rows, cells]`, row 0 the bottom, `phi1` in rows of
/// height `dz`, NaN above the deposit) as a deposit ([`Deposit::from_raster`]); refused
/// where nothing is deposited.
pub fn deposit_of_raster(
    rows: usize,
    cells: usize,
    phi1: &[f32],
    dz: f64,
    tolerance: f64,
) -> Result<Deposit, RasterError> {
    if !phi1.iter().any(|p| p.is_finite()) {
        return Err(RasterError::NoDeposit);
    }
    let deposit = Deposit::from_raster(rows, cells, phi1, dz, tolerance);
    if deposit.layer_count() == 0 {
        return Err(RasterError::Floating { until: "NaN" });
    }
    Ok(deposit)
}
