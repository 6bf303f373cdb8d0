//! A run watched live (the page of `strata serve`): after each step the watcher is asked
//! whether it wants a look; if so it is shown the run's frame, the kink's front and where
//! the run is, and it may hold the run there (a pause) before letting it go on. Nothing the
//! run computes depends on it.

use anyhow::Result;

use strata_core::model::Model;

use strata_files::config::OutputOptions;

use super::checkpoint::Saved;
use super::driver::{Recorder, RunModel};
use super::frames::{FrameDrawer, Framed};
use crate::render::{Image, Reduction};

/// What a live watcher is shown of the run.
pub struct View<'a> {
    /// Where the run is: `step N` or `t = T`.
    pub at: String,
    /// The run's position in its own unit (steps or time).
    pub position: f64,
    /// The run has come to its stop: the last look.
    pub last: bool,
    /// The front of the rolling stream (the kink): the column from 1, or `x`.
    pub front: f64,
    /// Draws the pile (or the deposit) with its rolling grains, as the animation's frames
    /// are drawn: a frame costs, so the watcher draws one only when it will send it.
    pub frame: &'a mut dyn FnMut() -> Image,
}

/// Something that watches a run live.
pub trait Live: Sync {
    /// Whether it wants a look at the run now.
    fn due(&self) -> bool;
    /// The run now; returns when the run may go on (a paused watcher holds it here, and a
    /// stop is the run's cancel token).
    fn show(&self, view: View<'_>);
}

/// The recorder that shows a run to `stop` to a [`Live`] watcher: its animation's frames,
/// `rows` high and annotated as `output` says, and always the last.
pub struct LiveRecorder<'a, M: Model> {
    live: &'a dyn Live,
    stop: &'a M::Stop,
    drawer: FrameDrawer,
}

impl<'a, M: RunModel + Framed> LiveRecorder<'a, M> {
    /// Shows the run of `model` to `stop` to `live`, its frames `rows` high drawn as
    /// `output` draws the animation's.
    pub fn new(
        live: &'a dyn Live,
        model: &M,
        stop: &'a M::Stop,
        output: &OutputOptions,
        rows: u64,
    ) -> Self {
        let options = super::picture_options(output, output.frame_pixels, Reduction::Mean);
        LiveRecorder {
            live,
            stop,
            drawer: FrameDrawer::new(model, output, rows, options),
        }
    }
}

impl<M: RunModel + Framed> Recorder<M> for LiveRecorder<'_, M> {
    fn due(&self, model: &M) -> bool {
        self.live.due() || model.reached(self.stop)
    }

    fn record(&mut self, model: &M) -> Result<()> {
        let drawer = &mut self.drawer;
        self.live.show(View {
            at: model.at(),
            position: model.position(),
            last: model.reached(self.stop),
            front: model.front_now(),
            frame: &mut || drawer.draw(model),
        });
        Ok(())
    }

    fn save(&mut self, _: &mut Saved) -> Result<()> {
        Ok(())
    }
}
