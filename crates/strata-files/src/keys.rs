//! Every key of a run file, once: its name, type, accepted range, default, meaning and
//! where its value goes. The validation ([`crate::config`]) reads each key through its
//! entry here and puts the value where the entry says ([`Goes`]), and the key tables of
//! docs/configuration.md are written from the same entries ([`update_reference`]; a test
//! keeps the two equal), so a range or a default is stated in one place only. A new
//! number of a model is its field in the model's `Spec` and its entry here, listed in its
//! section.

mod reference;

pub use reference::{reference_table, update_reference};

use strata_core::continuum::{ContinuumSpec, COURANT_RANGE, MIN_CELLS};
use strata_core::lattice::{LatticeSpec, MAX_SPECIES, MIN_COLUMNS, MIN_SPECIES};

/// Largest number of lattice columns accepted.
pub const MAX_COLUMNS: i64 = 100_000_000;
/// Largest per-step pour, repose slope, substrate depth or `epsilon` accepted.
pub const MAX_COUNT: i64 = 1_000_000;
/// Largest `max_height` accepted (heights are stored as 32-bit counts).
pub const MAX_HEIGHT: i64 = 2_000_000_000;
/// Largest number of steps accepted.
pub const MAX_STEPS: i64 = 1_000_000_000_000;
/// Largest simulated time or length accepted by the continuum model.
pub const MAX_TIME: f64 = 1e9;
/// Largest continuum inflow thickness, rate, speed or `epsilon` accepted.
pub const MAX_RATE: f64 = 1e6;
/// Largest continuum repose angle (a tangent) accepted.
pub const MAX_ANGLE: f64 = 1e3;
/// Largest number of continuum cells accepted.
pub const MAX_CELLS: i64 = 10_000_000;

/// What a key falls back to when a run file leaves it out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fallback<T: 'static> {
    /// The key must be given.
    Required,
    /// This value.
    Value(T),
    /// No value of the key's type: the run does without, or derives one (said in words).
    Otherwise(&'static str),
}

/// Where a key's value goes.
#[derive(Clone, Copy, Debug)]
pub enum Goes {
    /// Into the field of the lattice's description that the function sets, from an
    /// integer in the key's range.
    Lattice(fn(&mut LatticeSpec, i64)),
    /// Into a field of the continuum's description, from an integer in the key's range.
    ContinuumCount(fn(&mut ContinuumSpec, i64)),
    /// Into a field of the continuum's description, from a number in the key's range.
    Continuum(fn(&mut ContinuumSpec, f64)),
    /// Read by its section's validator, where the value takes more than a copy: a choice,
    /// an entry that stands for several keys (`N1 .. NK`), a default worked out from other
    /// keys, a stop, an output setting.
    Validator,
}

/// An integer key in `min..=max`.
#[derive(Clone, Copy, Debug)]
pub struct Int {
    pub name: &'static str,
    pub min: i64,
    pub max: i64,
    pub default: Fallback<i64>,
    pub meaning: &'static str,
    /// The lower end in words where it depends on another key (`max_height`).
    pub min_in_words: Option<&'static str>,
    /// A string accepted besides the integers (`"auto"`).
    pub word: Option<&'static str>,
    pub goes: Goes,
}

/// A finite number in `min..=max`, or above `min` when `above` (integers are accepted).
#[derive(Clone, Copy, Debug)]
pub struct Num {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub above: bool,
    pub default: Fallback<f64>,
    pub meaning: &'static str,
    /// A string accepted besides the numbers (`"auto"`).
    pub word: Option<&'static str>,
    pub goes: Goes,
}

/// One of a few strings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    pub name: &'static str,
    pub choices: &'static [&'static str],
    pub default: &'static str,
    pub meaning: &'static str,
}

/// `true` or `false`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bool {
    pub name: &'static str,
    pub default: bool,
    pub meaning: &'static str,
}

/// A part of the picture to draw: a table of two ranges, each `[lo, hi]` and optional.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub name: &'static str,
    /// The horizontal range, then the vertical one.
    pub parts: [Span; 2],
    pub meaning: &'static str,
}

/// One range of a [`Window`]: `name = [lo, hi]`, `min <= lo`, `hi <= max` (or the key
/// `max_key` where it is set), `lo <= hi` if `closed`, else `lo < hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    pub name: &'static str,
    pub integer: bool,
    pub min: f64,
    pub max: f64,
    /// The upper end where it is another key of the run (`columns`, `length`).
    pub max_key: Option<&'static str>,
    pub closed: bool,
}

impl Span {
    /// What is accepted, in words.
    pub fn accepted(&self) -> String {
        let kind = if self.integer { "integers" } else { "numbers" };
        let max = match self.max_key {
            Some(key) => format!("`{key}`"),
            None => self.max.to_string(),
        };
        let order = if self.closed { "lo <= hi" } else { "lo < hi" };
        format!(
            "`{} = [lo, hi]`, {kind} from {} to {max}, {order}",
            self.name, self.min
        )
    }
}

impl Window {
    pub fn accepted(&self) -> String {
        format!(
            "a table of {} and {}, each optional",
            self.parts[0].accepted(),
            self.parts[1].accepted()
        )
    }
}

/// A key of any type, for listing.
#[derive(Clone, Copy, Debug)]
pub enum Key {
    Int(&'static Int),
    Num(&'static Num),
    Choice(&'static Choice),
    Bool(&'static Bool),
    Window(&'static Window),
}

impl Int {
    /// What is accepted, in words, for messages and the reference.
    pub fn accepted(&self) -> String {
        let numbers = match self.min_in_words {
            Some(min) => format!("an integer from {min} to {}", self.max),
            None => format!("an integer from {} to {}", self.min, self.max),
        };
        or_word(numbers, self.word)
    }
}

impl Num {
    pub fn accepted(&self) -> String {
        let numbers = if self.above {
            format!("a number above {}, at most {}", self.min, self.max)
        } else {
            format!("a number from {} to {}", self.min, self.max)
        };
        or_word(numbers, self.word)
    }

    /// Whether `x` is in range.
    pub fn admits(&self, x: f64) -> bool {
        x.is_finite()
            && x <= self.max
            && if self.above {
                x > self.min
            } else {
                x >= self.min
            }
    }
}

/// `numbers`, or also `word` where a key accepts one.
fn or_word(numbers: String, word: Option<&str>) -> String {
    match word {
        Some(word) => format!("{numbers}, or \"{word}\""),
        None => numbers,
    }
}

impl Key {
    pub fn name(self) -> &'static str {
        match self {
            Key::Int(k) => k.name,
            Key::Num(k) => k.name,
            Key::Choice(k) => k.name,
            Key::Bool(k) => k.name,
            Key::Window(k) => k.name,
        }
    }

    /// What the key sets, in words.
    pub fn meaning(self) -> &'static str {
        match self {
            Key::Int(k) => k.meaning,
            Key::Num(k) => k.meaning,
            Key::Choice(k) => k.meaning,
            Key::Bool(k) => k.meaning,
            Key::Window(k) => k.meaning,
        }
    }

    /// What it accepts, in words.
    pub fn accepted(self) -> String {
        match self {
            Key::Int(k) => k.accepted(),
            Key::Num(k) => k.accepted(),
            Key::Choice(k) => k
                .choices
                .iter()
                .map(|c| format!("`\"{c}\"`"))
                .collect::<Vec<_>>()
                .join(", "),
            Key::Bool(_) => "true or false".to_string(),
            Key::Window(k) => k.accepted(),
        }
    }

    /// Its default, in words (Markdown: values in backticks).
    pub fn default(self) -> String {
        fn fallback<T: std::fmt::Display>(f: Fallback<T>) -> String {
            match f {
                Fallback::Required => "required".to_string(),
                Fallback::Value(v) => format!("`{v}`"),
                Fallback::Otherwise(words) => words.to_string(),
            }
        }
        match self {
            Key::Int(k) => fallback(k.default),
            Key::Num(k) => fallback(k.default),
            Key::Choice(k) => format!("`\"{}\"`", k.default),
            Key::Bool(k) => format!("`{}`", k.default),
            Key::Window(_) => "the whole pile".to_string(),
        }
    }
}

/// A table of a run file, for one model, with its keys in the order they are read.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    pub table: &'static str,
    /// `Some("lattice")` or `Some("continuum")` where the table's keys depend on the model.
    pub model: Option<&'static str>,
    pub keys: &'static [Key],
}

macro_rules! int {
    ($name:literal, $min:expr, $max:expr, $default:expr, $meaning:literal) => {
        int!($name, $min, $max, $default, $meaning, Goes::Validator)
    };
    ($name:literal, $min:expr, $max:expr, $default:expr, $meaning:literal, $goes:expr) => {
        Int {
            name: $name,
            min: $min,
            max: $max,
            default: $default,
            meaning: $meaning,
            min_in_words: None,
            word: None,
            goes: $goes,
        }
    };
}

macro_rules! num {
    ($name:literal, $min:expr, $max:expr, $default:expr, $meaning:literal) => {
        num!($name, $min, $max, $default, $meaning, Goes::Validator)
    };
    ($name:literal, above $min:expr, $max:expr, $default:expr, $meaning:literal) => {
        num!($name, above $min, $max, $default, $meaning, Goes::Validator)
    };
    ($name:literal, $min:expr, $max:expr, $default:expr, $meaning:literal, $goes:expr) => {
        Num {
            name: $name,
            min: $min,
            max: $max,
            above: false,
            default: $default,
            meaning: $meaning,
            word: None,
            goes: $goes,
        }
    };
    ($name:literal, above $min:expr, $max:expr, $default:expr, $meaning:literal, $goes:expr) => {
        Num {
            name: $name,
            min: $min,
            max: $max,
            above: true,
            default: $default,
            meaning: $meaning,
            word: None,
            goes: $goes,
        }
    };
}

use Fallback::{Otherwise, Required, Value};

/// `regime`, in both models.
pub const REGIME: Choice = Choice {
    name: "regime",
    choices: &["thin", "thick"],
    default: "thick",
    meaning: "`\"thin\"`: every rolling grain meets the surface; `\"thick\"`: percolation, \
              small rolling grains screen the large ones from the surface",
};
/// `boundary`, in both models.
pub const BOUNDARY: Choice = Choice {
    name: "boundary",
    choices: &["wall", "open"],
    default: "wall",
    meaning: "`\"wall\"`: a silo, grains that reach the last column or `x = L` stop there; \
              `\"open\"`: a free edge, grains leave",
};

/// The `[lattice]` table.
pub mod lattice {
    use super::*;

    pub const COLUMNS: Int = int!(
        "columns",
        MIN_COLUMNS as i64,
        MAX_COLUMNS,
        Required,
        "`L`, columns of the silo",
        Goes::Lattice(|s, n| s.columns = n as usize)
    );
    pub const SPECIES: Int = int!(
        "species",
        MIN_SPECIES as i64,
        MAX_SPECIES as i64,
        Value(2),
        "`K`, the number of species, numbered 1 (the smallest grain) to `K` (the largest)"
    );
    /// `N1 .. NK`, read as the names of [`POUR`].
    pub const N_A: Int = int!(
        "N1 .. NK",
        0,
        MAX_COUNT,
        Required,
        "`Na`: grains of species `a` poured at column 1 each step (for two species `N1` small, `N2` large; not all 0)"
    );
    /// The names of the `N_a` keys, species 1 first.
    pub const POUR: [&str; 9] = ["N1", "N2", "N3", "N4", "N5", "N6", "N7", "N8", "N9"];
    pub const EPSILON: Int = int!(
        "epsilon",
        0,
        MAX_COUNT,
        Value(1),
        "thick flow: a grain of species `a > 1` meets the surface only if fewer than `epsilon` grains of the smaller species (for two species: small grains) were in its packet at the start of the step (ignored in thin flow)",
        Goes::Lattice(|s, n| s.epsilon = n as u32)
    );
    /// `s11 .. sKK`, read as the names of [`SLOPES`].
    pub const S_AB: Int = int!(
        "s11 .. sKK",
        0,
        MAX_COUNT,
        Required,
        "`sab`: repose slope `s_ab` of a rolling grain of species `a` on a surface of species `b`, in cells per column, for every `a` and `b` up to `K` (for two species `s12` is a rolling small grain on large grains)"
    );
    /// The names of the `s_ab` keys: `SLOPES[a][b]`, species from 0.
    pub const SLOPES: [[&str; 9]; 9] = [
        [
            "s11", "s12", "s13", "s14", "s15", "s16", "s17", "s18", "s19",
        ],
        [
            "s21", "s22", "s23", "s24", "s25", "s26", "s27", "s28", "s29",
        ],
        [
            "s31", "s32", "s33", "s34", "s35", "s36", "s37", "s38", "s39",
        ],
        [
            "s41", "s42", "s43", "s44", "s45", "s46", "s47", "s48", "s49",
        ],
        [
            "s51", "s52", "s53", "s54", "s55", "s56", "s57", "s58", "s59",
        ],
        [
            "s61", "s62", "s63", "s64", "s65", "s66", "s67", "s68", "s69",
        ],
        [
            "s71", "s72", "s73", "s74", "s75", "s76", "s77", "s78", "s79",
        ],
        [
            "s81", "s82", "s83", "s84", "s85", "s86", "s87", "s88", "s89",
        ],
        [
            "s91", "s92", "s93", "s94", "s95", "s96", "s97", "s98", "s99",
        ],
    ];
    pub const SUBSTRATE: Int = int!(
        "substrate",
        0,
        MAX_COUNT,
        Value(1),
        "layers of substrate (behaving as large grains) under every column",
        Goes::Lattice(|s, n| s.substrate = n as u32)
    );
    pub const POURING: Choice = Choice {
        name: "pouring",
        choices: &["packets", "random"],
        default: "packets",
        meaning: "`\"packets\"`: `N_a` grains of each species every step; `\"random\"`: `N1 + ... + NK` grains every step, each of species `a` with probability `N_a / (N1 + ... + NK)`, drawn from the generator seeded by `seed`",
    };
    pub const SEED: Int = int!(
        "seed",
        0,
        i64::MAX,
        Value(1),
        "seed of the generator (PCG32) of random pouring and slope noise: a seed gives the same pile on every machine",
        Goes::Lattice(|s, n| s.seed = n as u64)
    );
    pub const SLOPE_NOISE: Int = int!(
        "slope_noise",
        0,
        MAX_COUNT,
        Value(0),
        "`q`: each grain that meets the surface has its repose slope `s_ab` shifted by an integer drawn uniformly from `-q` to `q` (rough, irregular grains)",
        Goes::Lattice(|s, n| s.slope_noise = n as u32)
    );

    pub const SECTION: Section = Section {
        table: "lattice",
        model: None,
        keys: &[
            Key::Int(&COLUMNS),
            Key::Choice(&REGIME),
            Key::Int(&SPECIES),
            Key::Int(&N_A),
            Key::Int(&EPSILON),
            Key::Int(&S_AB),
            Key::Int(&SUBSTRATE),
            Key::Choice(&BOUNDARY),
            Key::Choice(&POURING),
            Key::Int(&SEED),
            Key::Int(&SLOPE_NOISE),
        ],
    };

    /// `[stop]` of a lattice run: at least one of the two.
    pub const MAX_HEIGHT: Int = Int {
        min_in_words: Some("substrate + 1"),
        ..int!("max_height", 2, super::MAX_HEIGHT, Otherwise("none"), "stop once column 1 holds this many grains, substrate included (checked before each pour)")
    };
    pub const STEPS: Int = int!(
        "steps",
        1,
        MAX_STEPS,
        Otherwise("none"),
        "stop after this many steps"
    );

    pub const STOP: Section = Section {
        table: "stop",
        model: Some("lattice"),
        keys: &[Key::Int(&MAX_HEIGHT), Key::Int(&STEPS)],
    };
}

/// The `[continuum]` table.
pub mod continuum {
    use super::*;

    pub const LENGTH: Num = num!(
        "length",
        above 0.0,
        MAX_TIME,
        Required,
        "`L`, the silo, in units of `v / g`",
        Goes::Continuum(|s, x| s.length = x)
    );
    pub const CELLS: Int = int!(
        "cells",
        MIN_CELLS as i64,
        MAX_CELLS,
        Required,
        "grid cells (`dx = L / cells`)",
        Goes::ContinuumCount(|s, n| s.cells = n as usize)
    );
    pub const R1_0: Num = num!(
        "R1_0",
        0.0,
        MAX_RATE,
        Required,
        "inflow thickness `R1^0` of small rolling grains at `x = 0` (`R1_0` and `R2_0` not both 0)",
        Goes::Continuum(|s, x| s.r1_0 = x)
    );
    pub const R2_0: Num = num!(
        "R2_0",
        0.0,
        MAX_RATE,
        Required,
        "inflow thickness `R2^0` of large rolling grains",
        Goes::Continuum(|s, x| s.r2_0 = x)
    );
    pub const EPSILON: Num = num!(
        "epsilon",
        0.0,
        MAX_RATE,
        Value(0.25),
        "thick flow: percolation (only small grains meet the surface) where `R1 > epsilon` (ignored in thin flow)",
        Goes::Continuum(|s, x| s.epsilon = x)
    );
    pub const V: Num = num!(
        "v",
        above 0.0,
        MAX_RATE,
        Required,
        "rolling speed",
        Goes::Continuum(|s, x| s.v = x)
    );
    pub const THETA11: Num = num!(
        "theta11",
        0.0,
        MAX_ANGLE,
        Required,
        "repose angle (a tangent) `theta_11` of a rolling small grain on small grains",
        Goes::Continuum(|s, x| s.theta11 = x)
    );
    pub const THETA12: Num = num!(
        "theta12",
        0.0,
        MAX_ANGLE,
        Required,
        "`theta_12`: a rolling small grain on large grains",
        Goes::Continuum(|s, x| s.theta12 = x)
    );
    pub const THETA21: Num = num!(
        "theta21",
        0.0,
        MAX_ANGLE,
        Required,
        "`theta_21`: a rolling large grain on small grains",
        Goes::Continuum(|s, x| s.theta21 = x)
    );
    pub const THETA22: Num = num!(
        "theta22",
        0.0,
        MAX_ANGLE,
        Required,
        "`theta_22`: a rolling large grain on large grains",
        Goes::Continuum(|s, x| s.theta22 = x)
    );
    pub const G11: Num = num!(
        "g11",
        0.0,
        MAX_RATE,
        Required,
        "collision rate `gamma_11` (capture and amplification of small grains)",
        Goes::Continuum(|s, x| s.g11 = x)
    );
    pub const G22: Num = num!(
        "g22",
        0.0,
        MAX_RATE,
        Required,
        "`gamma_22` (large grains)",
        Goes::Continuum(|s, x| s.g22 = x)
    );
    pub const G12: Num = num!(
        "g12",
        0.0,
        MAX_RATE,
        Required,
        "cross-amplification `gamma_12`: static small grains set rolling by rolling large ones",
        Goes::Continuum(|s, x| s.g12 = x)
    );
    pub const G21: Num = num!(
        "g21",
        0.0,
        MAX_RATE,
        Required,
        "cross-amplification `gamma_21`: static large grains set rolling by rolling small ones",
        Goes::Continuum(|s, x| s.g21 = x)
    );
    pub const COURANT: Num = num!(
        "courant",
        COURANT_RANGE.0,
        COURANT_RANGE.1,
        Value(0.45),
        "fraction of the largest stable time step taken: at 0.45 the kink's period is within 3% of the small-step limit and the layer pairs within 10%; at 0.9, half the steps, the period within 3% too but the pairs up to 35% off (docs/numerics.md, \"The time step\")",
        Goes::Continuum(|s, x| s.courant = x)
    );
    pub const DEPOSIT_DZ: Num = num!("deposit_dz", above 0.0, MAX_TIME, Otherwise("`length / cells`"), "height of a row of `deposit.npy` and of the pictures");
    pub const DEPOSIT_TOLERANCE: Num = num!(
        "deposit_tolerance",
        0.0,
        1.0,
        Value(0.01),
        "deposits whose `phi1` differ by at most this merge into one layer of the record",
        Goes::Continuum(|s, x| s.deposit_tolerance = x)
    );

    pub const SECTION: Section = Section {
        table: "continuum",
        model: None,
        keys: &[
            Key::Num(&LENGTH),
            Key::Int(&CELLS),
            Key::Choice(&REGIME),
            Key::Num(&R1_0),
            Key::Num(&R2_0),
            Key::Num(&EPSILON),
            Key::Num(&V),
            Key::Num(&THETA11),
            Key::Num(&THETA12),
            Key::Num(&THETA21),
            Key::Num(&THETA22),
            Key::Num(&G11),
            Key::Num(&G22),
            Key::Num(&G12),
            Key::Num(&G21),
            Key::Choice(&BOUNDARY),
            Key::Num(&COURANT),
            Key::Num(&DEPOSIT_DZ),
            Key::Num(&DEPOSIT_TOLERANCE),
        ],
    };

    /// `[stop]` of a continuum run.
    pub const TIME: Num =
        num!("time", above 0.0, MAX_TIME, Required, "the simulated time at which the run ends");

    pub const STOP: Section = Section {
        table: "stop",
        model: Some("continuum"),
        keys: &[Key::Num(&TIME)],
    };
}

/// The `[output]` table; a few keys differ between the models.
pub mod output {
    use super::*;

    pub const STRETCH_LATTICE: Num = num!("stretch", 0.01, 100.0, Value(8.0), "horizontal stretch of pictures: a lattice column is drawn `stretch` rows wide; a continuum pile is drawn to scale times `stretch`");
    pub const STRETCH_CONTINUUM: Num = Num {
        default: Value(1.0),
        ..STRETCH_LATTICE
    };
    pub const PICTURE_PIXELS: Int = int!(
        "picture_pixels",
        16,
        16384,
        Value(2400),
        "longest side of `pile.png` or `deposit.png`, in pixels (larger piles are downsampled)"
    );
    /// The word of `frames_every` that spreads the frames over the run.
    pub const AUTO: &str = "auto";
    pub const FRAMES_EVERY_LATTICE: Int = Int {
        word: Some(AUTO),
        ..int!("frames_every", 1, MAX_STEPS, Otherwise("none: no animation"), "record the pile every this many steps (lattice) or time units (continuum) into `dynamics.gif`; `\"auto\"`: `max_frames` frames evenly over the whole run (the continuum's `stop.time`; the lattice's `stop.steps`, or where it stops by `max_height`, the steps a wall pile of its smallest repose slope (less `slope_noise`) takes to reach it, which a run steeper than that does not exceed, so its frames may be fewer but cover it); without the key, or with `pictures = false`, no animation"
    )};
    pub const FRAMES_EVERY_CONTINUUM: Num = Num {
        word: Some(AUTO),
        ..num!("frames_every", above 0.0, MAX_TIME, Otherwise("none: no animation"), "record the pile every this many steps (lattice) or time units (continuum) into `dynamics.gif`; `\"auto\"`: `max_frames` frames evenly over the whole run (the continuum's `stop.time`; the lattice's `stop.steps`, or where it stops by `max_height`, the steps a wall pile of its smallest repose slope (less `slope_noise`) takes to reach it, which a run steeper than that does not exceed, so its frames may be fewer but cover it); without the key, or with `pictures = false`, no animation"
        )
    };
    pub const FRAME_PIXELS: Int = int!(
        "frame_pixels",
        16,
        4096,
        Value(1000),
        "longest side of an animation frame"
    );
    pub const MAX_FRAMES: Int = int!(
        "max_frames",
        1,
        100_000,
        Value(600),
        "frames recorded at most (a warning says when it is reached); with `frames_every = \"auto\"`, the frames spread over the run"
    );
    pub const FRAME_DELAY: Int = int!(
        "frame_delay",
        1,
        1000,
        Value(5),
        "time a frame is shown, in hundredths of a second"
    );
    pub const FRAME_PNGS: Bool = Bool {
        name: "frame_pngs",
        default: false,
        meaning: "also write every frame as `frames/NNNNN.png`",
    };
    pub const PROFILE_EVERY: Num = num!("profile_every", above 0.0, MAX_TIME, Otherwise("none"), "continuum only: write the profiles every this many time units into `profiles.csv` (`t,x,h,R1,R2,phi1,theta`), after the first step at or past each multiple (`t` is that step's time; no step is shortened, so recording does not change the run)");
    pub const CHECKPOINT_EVERY_LATTICE: Int = int!("checkpoint_every", 1, MAX_STEPS, Otherwise("none"), "also write the run's full state to `checkpoint.strata` every this many steps (lattice) or time units (continuum), atomically, so that a run killed outright loses at most this much (`strata resume`); an interrupted and a finished run write one in any case");
    pub const CHECKPOINT_EVERY_CONTINUUM: Num = num!("checkpoint_every", above 0.0, MAX_TIME, Otherwise("none"), "also write the run's full state to `checkpoint.strata` every this many steps (lattice) or time units (continuum), atomically, so that a run killed outright loses at most this much (`strata resume`); an interrupted and a finished run write one in any case");
    pub const ANNOTATE: Bool = Bool {
        name: "annotate",
        default: true,
        meaning: "draw `pile.png`, `deposit.png` and the animation's frames with axes in the run's units, a legend of the colours, the stretch when there is one and the step or time of each frame; `false`: the bare picture, one pixel per pixel of the pile, for figures that draw their own axes",
    };
    pub const PICTURES: Bool = Bool {
        name: "pictures",
        default: true,
        meaning: "`false`: write no pictures, plots or animation (`pile.png` or `deposit.png`, `phi1.svg`, `kink.svg`, `dynamics.gif`; `frames_every` is then ignored), only the data files, `summary.json` and `config.toml`; for sweeps of many runs",
    };

    pub const WINDOW_LATTICE: Window = Window {
        name: "window",
        parts: [
            Span {
                name: "columns",
                integer: true,
                min: 1.0,
                max: MAX_COLUMNS as f64,
                max_key: Some("lattice.columns"),
                closed: true,
            },
            Span {
                name: "rows",
                integer: true,
                min: 0.0,
                max: super::MAX_HEIGHT as f64,
                max_key: None,
                closed: false,
            },
        ],
        meaning: "draw only this part of the pile in `pile.png` or `deposit.png`, at the same rule for its size: lattice columns `lo` to `hi` (from 1, both drawn) and heights `lo` to `hi` (rows `lo` to `hi - 1` of `pile.npy`, white above the pile); continuum `x` from `lo` to `hi` and heights `h` from `lo` to `hi`, in the run's units, to the cells and rows of `deposit_dz` that hold them; animation frames show the whole pile",
    };
    pub const WINDOW_CONTINUUM: Window = Window {
        parts: [
            Span {
                name: "x",
                integer: false,
                min: 0.0,
                max: MAX_TIME,
                max_key: Some("continuum.length"),
                closed: false,
            },
            Span {
                name: "h",
                integer: false,
                min: 0.0,
                max: MAX_TIME,
                max_key: None,
                closed: false,
            },
        ],
        ..WINDOW_LATTICE
    };

    pub const LATTICE: Section = Section {
        table: "output",
        model: Some("lattice"),
        keys: &[
            Key::Num(&STRETCH_LATTICE),
            Key::Int(&PICTURE_PIXELS),
            Key::Int(&FRAMES_EVERY_LATTICE),
            Key::Int(&FRAME_PIXELS),
            Key::Int(&MAX_FRAMES),
            Key::Int(&FRAME_DELAY),
            Key::Bool(&FRAME_PNGS),
            Key::Int(&CHECKPOINT_EVERY_LATTICE),
            Key::Bool(&PICTURES),
            Key::Bool(&ANNOTATE),
            Key::Window(&WINDOW_LATTICE),
        ],
    };
    pub const CONTINUUM: Section = Section {
        table: "output",
        model: Some("continuum"),
        keys: &[
            Key::Num(&STRETCH_CONTINUUM),
            Key::Int(&PICTURE_PIXELS),
            Key::Num(&FRAMES_EVERY_CONTINUUM),
            Key::Int(&FRAME_PIXELS),
            Key::Int(&MAX_FRAMES),
            Key::Int(&FRAME_DELAY),
            Key::Bool(&FRAME_PNGS),
            Key::Num(&PROFILE_EVERY),
            Key::Num(&CHECKPOINT_EVERY_CONTINUUM),
            Key::Bool(&PICTURES),
            Key::Bool(&ANNOTATE),
            Key::Window(&WINDOW_CONTINUUM),
        ],
    };
}

/// Every section, in the order of the reference.
pub const SECTIONS: [Section; 6] = [
    lattice::SECTION,
    continuum::SECTION,
    lattice::STOP,
    continuum::STOP,
    output::LATTICE,
    output::CONTINUUM,
];

/// The entry of the integer key `name` of the run-file table `table` (`"lattice"`,
/// `"columns"`); for a species' key, `N1 .. N9` or `s11 .. s99`, the entry that stands for
/// them all. `None` where the table has no integer key of that name.
pub fn int_key(table: &str, name: &str) -> Option<Int> {
    if table == "lattice" {
        if lattice::POUR.contains(&name) {
            return Some(lattice::N_A);
        }
        if lattice::SLOPES.iter().flatten().any(|&s| s == name) {
            return Some(lattice::S_AB);
        }
    }
    SECTIONS
        .iter()
        .filter(|s| s.table == table)
        .flat_map(|s| s.keys)
        .find_map(|k| match k {
            Key::Int(int) if int.name == name => Some(**int),
            _ => None,
        })
}
