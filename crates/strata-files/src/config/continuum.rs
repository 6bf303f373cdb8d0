//! The `[continuum]` section (and the continuum's `[stop]`) validated into
//! `ContinuumParams` and `ContinuumStop`.

use super::*;

pub(super) fn validate_continuum(
    source: &Source,
    table: &toml::Table,
    stop_table: &toml::Table,
    warnings: &mut Vec<String>,
) -> Result<(ContinuumParams, ContinuumStop), ConfigError> {
    let mut t = Section::new(source, "continuum", table);
    t.refuse_unknown(&names(ck::SECTION.keys))?;
    let length = t.num_value(&ck::LENGTH)?;
    let cells = t.int_value(&ck::CELLS)? as usize;
    let regime = t.regime()?;
    let r1_0 = t.num_value(&ck::R1_0)?;
    let r2_0 = t.num_value(&ck::R2_0)?;
    let epsilon_given = t.num(&ck::EPSILON)?;
    let epsilon = t.or_default("epsilon", epsilon_given, ck::EPSILON.default, || {
        ck::EPSILON.accepted()
    })?;
    let v = t.num_value(&ck::V)?;
    let theta11 = t.num_value(&ck::THETA11)?;
    let theta12 = t.num_value(&ck::THETA12)?;
    let theta21 = t.num_value(&ck::THETA21)?;
    let theta22 = t.num_value(&ck::THETA22)?;
    let g11 = t.num_value(&ck::G11)?;
    let g22 = t.num_value(&ck::G22)?;
    let g12 = t.num_value(&ck::G12)?;
    let g21 = t.num_value(&ck::G21)?;
    let boundary = t.boundary()?;
    let courant = t.num_value(&ck::COURANT)?;
    // The default row of the deposit is a cell's width.
    let deposit_dz = t.num(&ck::DEPOSIT_DZ)?.unwrap_or(length / cells as f64);
    let deposit_tolerance = t.num_value(&ck::DEPOSIT_TOLERANCE)?;
    t.finish()?;
    if r1_0 == 0.0 && r2_0 == 0.0 {
        return Err(source.key_error(
            "continuum.R2_0",
            "R1_0 and R2_0 are both 0: nothing would be poured; set at least one above 0".into(),
        ));
    }
    let params = ContinuumParams::new(ContinuumSpec {
        length,
        cells,
        regime,
        r1_0,
        r2_0,
        epsilon,
        v,
        theta11,
        theta12,
        theta21,
        theta22,
        g11,
        g22,
        g12,
        g21,
        boundary,
        courant,
        deposit_dz,
        deposit_tolerance,
    })
    .map_err(|e| source.invalid("continuum", e))?;
    warn_unmet_assumptions(
        warnings,
        "continuum",
        regime == Regime::Thin && not_default(epsilon_given, ck::EPSILON.default),
        [
            (
                theta21 < theta11,
                "theta21 < theta11: large grains roll more easily on small grains than small ones do",
            ),
            (
                theta22 < theta12,
                "theta22 < theta12: large grains roll more easily on large grains than small ones do",
            ),
        ],
        "section IV.A",
    );

    let mut t = Section::new(source, "stop", stop_table);
    t.refuse_unknown(&names(ck::STOP.keys))?;
    let time = t.num_value(&ck::TIME)?;
    t.finish()?;
    let stop = ContinuumStop::new(time).map_err(|e| source.invalid("stop", e))?;
    Ok((params, stop))
}
