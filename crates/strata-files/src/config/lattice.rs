//! The `[lattice]` section (and the lattice's `[stop]`) validated into `LatticeParams` and
//! `LatticeStop`, with the warnings of a run that the estimate of its grains says is odd.

use super::*;

pub(super) fn count(n: i64) -> u32 {
    // Validated ranges keep every count below 2^31.
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// An upper estimate of the grains a run can leave in the pile.
pub(super) fn grain_bound(params: &LatticeParams, stop: &LatticeStop) -> u64 {
    let (by_steps, by_height) = grain_bounds(params, stop);
    match (by_steps, by_height) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 0,
    }
}

/// The grains a run can pour by its steps, and hold by its height: stopped by height,
/// columns stay below about max_height plus one pour ([`tallest_column`]).
pub(super) fn grain_bounds(
    params: &LatticeParams,
    stop: &LatticeStop,
) -> (Option<u64>, Option<u64>) {
    let by_steps = stop.steps().map(|s| s.saturating_mul(params.flux()));
    let by_height = stop
        .max_height()
        .map(|h| (params.columns as u64).saturating_mul(tallest_column(params, h)));
    (by_steps, by_height)
}

/// About the tallest a column gets in a run stopped at `max_height`.
pub(super) fn tallest_column(params: &LatticeParams, max_height: u32) -> u64 {
    u64::from(max_height) + params.flux() + 2
}

/// What to lower for a run to pour fewer grains: the stop that bounds them, or where its
/// height does, the larger of the pile's width and height.
pub(super) fn fewer_grains(params: &LatticeParams, stop: &LatticeStop) -> String {
    let (by_steps, by_height) = grain_bounds(params, stop);
    let columns = params.columns as u64;
    match (stop.steps(), stop.max_height()) {
        (Some(steps), _) if by_height.is_none_or(|b| by_steps.is_some_and(|a| a <= b)) => {
            format!(
                "lower stop.steps ({steps} steps of {} grains)",
                params.flux()
            )
        }
        (_, Some(h)) if columns >= tallest_column(params, h) => format!(
            "lower lattice.columns ({columns} columns, each up to about {} grains high)",
            tallest_column(params, h)
        ),
        _ => format!(
            "lower stop.max_height or set stop.steps ({columns} columns up to about {} \
             grains high)",
            stop.max_height().map_or(0, |h| tallest_column(params, h))
        ),
    }
}

pub(super) fn validate_lattice(
    source: &Source,
    table: &toml::Table,
    stop_table: &toml::Table,
    warnings: &mut Vec<String>,
) -> Result<(LatticeParams, LatticeStop), ConfigError> {
    let mut t = Section::new(source, "lattice", table);
    // The species first, which name the keys accepted: a misspelt `colums` is then named
    // as unknown, not taken for a missing `columns`.
    let species = t.int_value(&lk::SPECIES)? as usize;
    t.beyond_species(species)?;
    // The keys in the registry's order, `N1 .. NK` and `s11 .. sKK` spelt out.
    let mut accepted = Vec::new();
    for key in lk::SECTION.keys {
        match key.name() {
            name if name == lk::N_A.name => accepted.extend(&lk::POUR[..species]),
            name if name == lk::S_AB.name => {
                accepted.extend(lk::SLOPES[..species].iter().flat_map(|row| &row[..species]))
            }
            name => accepted.push(name),
        }
    }
    t.refuse_unknown(&accepted)?;
    let mut spec = LatticeSpec::default();
    for &key in lk::SECTION.keys {
        if t.place_in_lattice(key, &mut spec)? {
            continue;
        }
        match key.name() {
            "species" => {}
            "regime" => spec.regime = t.regime()?,
            "boundary" => spec.boundary = t.boundary()?,
            "pouring" => {
                spec.pouring = match t.choice(&lk::POURING)? {
                    "random" => Pouring::Random,
                    _ => Pouring::Packets,
                }
            }
            name if name == lk::N_A.name => {
                spec.pour = lk::POUR[..species]
                    .iter()
                    .map(|name| t.count_named(&lk::N_A, name))
                    .collect::<Result<_, _>>()?
            }
            name if name == lk::S_AB.name => {
                spec.slopes = lk::SLOPES[..species]
                    .iter()
                    .map(|row| {
                        row[..species]
                            .iter()
                            .map(|name| t.count_named(&lk::S_AB, name))
                            .collect::<Result<_, _>>()
                    })
                    .collect::<Result<_, _>>()?
            }
            _ => return Err(t.unplaced(key)),
        }
    }
    t.finish()?;
    if spec.pour.iter().all(|&n| n == 0) {
        let last = lk::POUR[species - 1];
        return Err(source.key_error(
            &format!("lattice.{last}"),
            format!(
                "{} are all 0: nothing would be poured; set at least one to 1 or more",
                lk::POUR[..species].join(", ")
            ),
        ));
    }
    let params = LatticeParams::new(spec).map_err(|e| source.invalid("lattice", e))?;
    let s = |a: usize, b: usize| params.s(a, b);
    let big = species - 1;
    let inequalities = if species == 2 {
        [
            (
                s(1, 0) < s(0, 0),
                "s21 < s11: large grains roll more easily than small ones on small grains",
            ),
            (
                s(1, 1) < s(0, 1),
                "s22 < s12: large grains roll more easily than small ones on large grains",
            ),
        ]
    } else {
        // Section II's assumptions, for every pair of neighbouring species.
        [
            (
                (1..species).all(|a| (0..species).all(|b| s(a, b) < s(a - 1, b))),
                "that larger grains roll more easily than smaller ones on every surface \
                 (s_ab < s_(a-1)b)",
            ),
            (s(0, 0) < s(big, big), "s11 < sKK"),
        ]
    };
    warn_unmet_assumptions(
        warnings,
        "lattice",
        params.regime == Regime::Thin
            && not_default(i64::from(params.epsilon), lk::EPSILON.default),
        inequalities,
        if species == 2 {
            "eqs. t2, t3"
        } else {
            "section II, for each pair of species"
        },
    );

    let mut t = Section::new(source, "stop", stop_table);
    t.refuse_unknown(&names(lk::STOP.keys))?;
    let max_height = t.int_from(&lk::MAX_HEIGHT, i64::from(params.substrate) + 1)?;
    let steps = t.int(&lk::STEPS)?;
    t.finish()?;
    let stop = LatticeStop::new(max_height.map(count), steps.map(|s| s as u64)).map_err(|_| {
        source.file_error(format!(
            "[stop] needs max_height ({}) and/or steps ({})",
            lk::MAX_HEIGHT.accepted(),
            lk::STEPS.accepted()
        ))
    })?;
    if let (Boundary::Open, Some(h), None) = (params.boundary, max_height, steps) {
        // With a free edge, h_i <= h_{i+1} + max s + 1 and the last column sits on the floor,
        // so column 1 can never exceed this: the run would not end.
        let reachable = i64::from(params.substrate)
            + params.columns as i64 * (i64::from(params.max_slope()) + 1);
        if h > reachable {
            return Err(source.key_error(
                "stop.max_height",
                format!(
                    "is {h}, but with boundary = \"open\" column 1 can never exceed {reachable} \
                     (substrate + columns * (largest s + 1)); lower it or set stop.steps"
                ),
            ));
        }
    }
    if grain_bound(&params, &stop) > u64::from(u32::MAX) {
        return Err(source.file_error(format!(
            "this run could pour up to {} grains, more than the {} a column's height can \
             count; {}",
            grain_bound(&params, &stop),
            u32::MAX,
            fewer_grains(&params, &stop)
        )));
    }
    Ok((params, stop))
}
