//! A sandbox session's journal: a replay written as the session goes, by a thread of its own.
//!
//! The thread owns the file. The session hands it whole ticks (their lines formatted by
//! [`crate::replay`]) through a channel and never waits for the disk; the thread writes what it
//! holds at most [`FLUSH_INTERVAL`] after it arrived, whatever the session is doing (a slow
//! tick, a pause, a modal dialog), and only whole ticks reach the file. A session ended
//! normally writes the end marker (`end N`); a killed one leaves a journal that replays to its
//! last whole tick and says it was cut off.
//!
//! A journal is created new (`create_new`), never over another file: two sandboxes never share
//! one. A write error is kept ([`Journal::error`], shown in the status line) and the journal
//! stops writing to that file (what is on disk stays a replay cut off at a whole tick, or at
//! worst in its last line); the session goes on.

use crate::output::{OutputError, create_new_unique};
use crate::replay::{config_text, end_text, header_text, tick_text};
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::SimEvent;
use std::fs::File;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The longest a tick handed to the journal waits before it is written to the file.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(250);

/// The most bytes the writer holds before writing them at once (a burst of large ticks).
const HELD_BYTES: usize = 1 << 20;

enum Msg {
    /// Whole lines to append.
    Lines(String),
    /// Start over, from the beginning of the file, with these lines.
    Restart(String),
    /// The last lines: write them and stop.
    End(String),
}

/// A journal being written (see the module's documentation).
pub struct Journal {
    tx: Option<Sender<Msg>>,
    thread: Option<JoinHandle<()>>,
    error: Arc<Mutex<Option<String>>>,
    path: PathBuf,
    last_tick: u64,
}

impl Journal {
    /// Creates a journal at the first free name of `names` (`names(0)`, `names(1)`, …), for
    /// the scenario `scenario_text`.
    ///
    /// # Errors
    /// The file cannot be created (the error names it).
    pub fn create(
        names: impl FnMut(u32) -> PathBuf,
        scenario_text: &str,
    ) -> Result<Self, OutputError> {
        let (file, path) = create_new_unique(names)?;
        Ok(Self::over(file, path, scenario_text))
    }

    /// A journal written into `file` (opened for writing, empty), `path` naming it in errors.
    pub fn over(mut file: File, path: PathBuf, scenario_text: &str) -> Self {
        // The header and scenario go to the file before anything else happens, so a journal
        // killed at once is a replay cut off after tick 0, not an empty file.
        let header = file.write_all(header_text(scenario_text).as_bytes());
        let error = Arc::new(Mutex::new(None));
        let (tx, rx) = mpsc::channel();
        let mut j = Self { tx: None, thread: None, error, path, last_tick: 0 };
        if let Err(e) = header {
            // Nothing more goes to a file whose header did not.
            j.fail(e);
            return j;
        }
        let (shared, name) = (j.error.clone(), j.path.clone());
        j.thread = std::thread::Builder::new()
            .name("dentlab-journal".into())
            .spawn(move || write_loop(file, &name, &rx, &shared))
            .ok();
        if j.thread.is_none() {
            j.fail("cannot start the journal's writer thread");
        } else {
            j.tx = Some(tx);
        }
        j
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The first write error, `PATH: what` (the journal has stopped writing since).
    pub fn error(&self) -> Option<String> {
        self.error.lock().map_or_else(|p| p.into_inner().clone(), |e| e.clone())
    }

    fn fail(&self, message: impl std::fmt::Display) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(format!("{}: {message}", self.path.display()));
        }
    }

    fn send(&mut self, msg: Msg) {
        if let Some(tx) = &self.tx
            && tx.send(msg).is_err()
        {
            self.fail("the journal's writer thread stopped");
            self.tx = None;
        }
    }

    /// Records that the configuration is `config` from the next tick on.
    pub fn configure(&mut self, config: &SimulationConfiguration) {
        match config_text(config) {
            Ok(s) => self.send(Msg::Lines(s)),
            Err(e) => self.fail(e),
        }
    }

    /// Records one tick (written within [`FLUSH_INTERVAL`]).
    pub fn tick(&mut self, tick: u64, hash: u64, events: &[SimEvent]) {
        match tick_text(tick, hash, events) {
            Ok(s) => {
                self.last_tick = tick;
                self.send(Msg::Lines(s));
            }
            Err(e) => self.fail(e),
        }
    }

    /// Starts the file over with a new start (the same file: nothing had run yet).
    pub fn restart(&mut self, scenario_text: &str) {
        self.last_tick = 0;
        self.send(Msg::Restart(header_text(scenario_text)));
    }

    /// Writes the end marker, waits for everything to reach the file and closes it.
    ///
    /// # Errors
    /// The first write error, if any.
    pub fn finish(mut self) -> Result<(), String> {
        self.close();
        self.error().map_or(Ok(()), Err)
    }

    fn close(&mut self) {
        self.send(Msg::End(end_text(self.last_tick)));
        self.tx = None;
        if let Some(t) = self.thread.take()
            && t.join().is_err()
        {
            self.fail("the journal's writer thread panicked");
        }
    }
}

impl Drop for Journal {
    fn drop(&mut self) {
        self.close();
    }
}

/// The writer thread: appends what arrives, writes it out at most [`FLUSH_INTERVAL`] after it
/// arrived; after a write error it writes nothing more.
fn write_loop(mut file: File, path: &Path, rx: &Receiver<Msg>, error: &Mutex<Option<String>>) {
    let mut held: Vec<u8> = Vec::new();
    let mut due: Option<Instant> = None;
    let mut failed = false;
    let write_out = |file: &mut File, held: &mut Vec<u8>, failed: &mut bool| {
        if !*failed
            && !held.is_empty()
            && let Err(e) = file.write_all(held).and_then(|()| file.flush())
        {
            *failed = true;
            let mut slot = error.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| format!("{}: {e}", path.display()));
        }
        held.clear();
    };
    loop {
        let msg = match due {
            Some(at) => rx.recv_timeout(at.saturating_duration_since(Instant::now())),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        match msg {
            Ok(Msg::Lines(s)) => {
                held.extend_from_slice(s.as_bytes());
                due.get_or_insert_with(|| Instant::now() + FLUSH_INTERVAL);
                if held.len() >= HELD_BYTES {
                    write_out(&mut file, &mut held, &mut failed);
                    due = None;
                }
            }
            Ok(Msg::Restart(s)) => {
                held.clear();
                if !failed && let Err(e) = file.set_len(0).and_then(|()| file.rewind()) {
                    failed = true;
                    let mut slot = error.lock().unwrap_or_else(|p| p.into_inner());
                    slot.get_or_insert_with(|| format!("{}: {e}", path.display()));
                }
                held.extend_from_slice(s.as_bytes());
                write_out(&mut file, &mut held, &mut failed);
                due = None;
            }
            Ok(Msg::End(s)) => {
                held.extend_from_slice(s.as_bytes());
                write_out(&mut file, &mut held, &mut failed);
                return;
            }
            Err(RecvTimeoutError::Timeout) => {
                write_out(&mut file, &mut held, &mut failed);
                due = None;
            }
            Err(RecvTimeoutError::Disconnected) => {
                write_out(&mut file, &mut held, &mut failed);
                return;
            }
        }
    }
}
