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
    let mut spec = ContinuumSpec::default();
    let mut deposit_dz = None;
    for &key in ck::SECTION.keys {
        if t.place_in_continuum(key, &mut spec)? {
            continue;
        }
        match key.name() {
            "regime" => spec.regime = t.regime()?,
            "boundary" => spec.boundary = t.boundary()?,
            "deposit_dz" => deposit_dz = t.num(&ck::DEPOSIT_DZ)?,
            _ => return Err(t.unplaced(key)),
        }
    }
    // The default row of the deposit is a cell's width.
    spec.deposit_dz = deposit_dz.unwrap_or(spec.length / spec.cells as f64);
    t.finish()?;
    if spec.r1_0 == 0.0 && spec.r2_0 == 0.0 {
        return Err(source.key_error(
            "continuum.R2_0",
            "R1_0 and R2_0 are both 0: nothing would be poured; set at least one above 0".into(),
        ));
    }
    let params = ContinuumParams::new(spec).map_err(|e| source.invalid("continuum", e))?;
    warn_unmet_assumptions(
        warnings,
        "continuum",
        params.regime == Regime::Thin && not_default(params.epsilon, ck::EPSILON.default),
        [
            (
                params.theta21 < params.theta11,
                "theta21 < theta11: large grains roll more easily on small grains than small ones do",
            ),
            (
                params.theta22 < params.theta12,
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
