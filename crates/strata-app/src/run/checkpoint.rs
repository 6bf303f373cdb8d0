//! A run's checkpoints, for either model: what a checkpoint holds of a run (the model, the
//! record of its fronts, the animation's state, and the output files written so far, or
//! their length and hash where they are in the folder), how it is written, and how a
//! resumed run starts from one.

use std::path::Path;

use anyhow::{bail, Context, Result};
use strata_core::model::Model;
use strata_files::checkpoint::{
    self, FramesState, Header, SavedFile, SavedRun, SavedRunRef, CHECKPOINT,
};
use strata_files::config::{OutputOptions, ResolvedStop, RunConfig};

use super::driver::{Last, Ran, RunModel};
use crate::output::OutputDir;

/// What a model's run needs besides its parameters to write checkpoints: where it writes,
/// what it records, and the header of its checkpoints.
pub struct Session<'a> {
    pub dir: &'a OutputDir,
    pub output: &'a OutputOptions,
    pub header: Header,
}

/// What the recorders had written at a checkpoint: their files with the lengths they had
/// (the animation, `profiles.csv`, frame PNGs, which only grow), and the animation's state.
#[derive(Clone, Debug, Default)]
pub struct Saved {
    pub files: Vec<(String, u64)>,
    pub frames: Option<FramesState>,
}

impl Session<'_> {
    /// Writes a checkpoint of the run as it goes, atomically, into the destination folder:
    /// `model` and `record` with what the recorders had `saved`, the bytes of their files
    /// held in it (they are in the staging folder, which a run killed outright loses);
    /// returns its size in bytes.
    pub fn checkpoint<M: RunModel>(
        &self,
        model: &M,
        record: &M::Record,
        saved: &Saved,
    ) -> Result<u64> {
        self.write(&self.dir.checkpoint()?, model, record, saved, true)
    }

    /// Writes the checkpoint a run ends with, from which a finished run is extended or an
    /// interrupted one resumed. It goes into the staging folder, and into the destination
    /// with the files it names there by their length and hash, instead of a copy of them.
    pub fn last_checkpoint<M: RunModel>(&self, ran: &Ran<M>) -> Result<()> {
        let path = self.dir.file(CHECKPOINT);
        match &ran.last {
            Some(Last::End(saved)) => self.write(&path, &ran.model, &ran.record, saved, false)?,
            Some(Last::BeforeLanding(before)) => {
                self.write(&path, &before.model, &before.record, &before.saved, false)?
            }
            None => return Ok(()),
        };
        Ok(())
    }

    /// Writes a checkpoint to `path`: the files' bytes `held` in it, or their length and
    /// hash.
    fn write<M: RunModel>(
        &self,
        path: &Path,
        model: &M,
        record: &M::Record,
        saved: &Saved,
        held: bool,
    ) -> Result<u64> {
        let header = Header {
            model: M::NAME.to_string(),
            position: model.at(),
            ..self.header.clone()
        };
        let mut files = Vec::with_capacity(saved.files.len());
        for (name, length) in &saved.files {
            let path = self.dir.file(name);
            let mut bytes =
                std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
            bytes.truncate(*length as usize);
            let file = match held {
                true => SavedFile::Held(bytes),
                false => SavedFile::in_folder(&bytes),
            };
            files.push((name.clone(), file));
        }
        let state = SavedRunRef {
            model,
            record,
            frames: saved.frames,
        };
        Ok(checkpoint::write(path, &header, &state, &files)?)
    }
}

/// How a model's run begins: afresh, or from a checkpoint's state and files, with the stop
/// of the run that wrote it.
pub enum Start<M: Model> {
    Fresh,
    Resumed {
        run: SavedRun<M>,
        files: Vec<(String, Vec<u8>)>,
        was: ResolvedStop,
    },
}

impl<M: Model> Start<M> {
    /// From the checkpoint being resumed, if any, of a run of `params`.
    pub fn of(resumed: Option<checkpoint::Checkpoint>, params: &M::Params) -> Result<Self> {
        let Some(saved) = resumed else {
            return Ok(Start::Fresh);
        };
        if saved.header.model != M::NAME {
            bail!(
                "the checkpoint is of a {} run, not {}",
                saved.header.model,
                M::NAME
            );
        }
        let run: SavedRun<M> = saved.state()?;
        let fits = || -> Result<()> {
            anyhow::ensure!(
                run.model.params() == params,
                "its model's parameters are not those of its configuration"
            );
            run.model.check_record(&run.record)?;
            Ok(run.model.check()?)
        };
        fits().context("the checkpoint cannot be resumed")?;
        let was = RunConfig::parse("the checkpoint's configuration", &saved.header.config, &[])?
            .resolved()
            .stop;
        Ok(Start::Resumed {
            run,
            files: saved.file_bytes()?,
            was,
        })
    }
}

/// Writes the files a resumed run had written when checkpointed into its new staging
/// folder; returns the animation's bytes so far, if there was one.
pub fn restore_files(dir: &OutputDir, files: Vec<(String, Vec<u8>)>) -> Result<Option<Vec<u8>>> {
    let mut gif = None;
    for (name, bytes) in files {
        if name == "dynamics.gif" {
            gif = Some(bytes);
            continue;
        }
        // Names are checked: a damaged list cannot write outside the folder.
        let plain =
            |part: &str| !part.is_empty() && part != ".." && part != "." && !part.contains('\\');
        if !name.split('/').all(plain) || name.split('/').count() > 2 {
            bail!("the checkpoint names a file {name:?} that no run writes");
        }
        if let Some((folder, _)) = name.split_once('/') {
            dir.subfolder(folder)?;
        }
        let path = dir.file(&name);
        std::fs::write(&path, bytes).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(gif)
}
