//! N environments stepped together with auto-reset ([`VecEnvironment`]).
//!
//! Env i draws its waypoints from its own stream, `ChaCha8Rng::seed_from_u64(seed)` with
//! `set_stream(i)`, so what env i does depends only on (seed, i) and its actions — never on the
//! number of threads. With `threads > 1` the envs are split into contiguous chunks, one per thread;
//! the calling thread steps chunk 0 and persistent workers the others (spin briefly, then park).
//! A chunk whose worker has not picked up the command by the time the caller is done with its own
//! is run by the caller (each chunk runs exactly once per step, whoever runs it).
//! A step of one env costs ~0.1 µs, so threads pay off only for many envs per thread; see
//! [`MIN_ENVS_PER_THREAD`] and `docs/performance.md`.
//!
//! Two auto-reset modes ([`AutoReset`], Gymnasium 1.x's names): same-step (the default, which
//! the trainer uses) resets an ended env inside the step that ended it; next-step leaves it at its
//! final state and resets it in place of its next step. Either way the final observation and
//! `info` of the last ended episode of every env are kept ([`VecEnv::write_infos`]).
//!
//! [`VecEnvironment::save_state`] saves, for every env in index order (whichever thread holds
//! it), its RNG stream and its episode in progress ([`WaypointEnv`]'s saved episode), so that
//! `flyonic train --resume` continues bit for bit, with any thread count.

use crate::env::config::EnvConfig;
use crate::env::environment::{Environment, StepInfo};
use crate::env::termination::EndReason;
use crate::env::vec::autoreset::{step_all, Member, Out, Stepped};
use crate::env::vec::{EpisodeSummary, VecEnvironment};
use crate::env::vehicle::Vehicle;
use crate::env::waypoint_env::{EpisodeState, WaypointEnv};
use crate::error::{Error, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// [`make_vec_env`](crate::env::make_vec_env) uses at most `n_envs / MIN_ENVS_PER_THREAD` threads:
/// below that the hand-off between threads costs more than the stepping it shares.
pub const MIN_ENVS_PER_THREAD: usize = 64;

/// The RNG stream of env `index` under `seed`.
pub fn env_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// When the next episode of an env that has ended starts (Gymnasium 1.x's autoreset modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AutoReset {
    /// In the step that ended the episode (default): that step's `obs` row is the first
    /// observation of the next episode, the final one is kept aside ([`VecEnv::write_infos`]).
    #[default]
    SameStep,
    /// In the env's next step instead of stepping it: the ending step's `obs` row is the final
    /// observation; the next step ignores the env's action, resets it and reports reward 0,
    /// `done = false` and the first observation of the new episode.
    NextStep,
}

struct Slot<V: Vehicle> {
    env: WaypointEnv<V>,
    rng: ChaCha8Rng,
    /// Next-step mode: the episode has ended and the next step resets.
    pending_reset: bool,
    /// Observation and `info` after the last step of the last ended episode.
    final_obs: Vec<f64>,
    final_info: Option<StepInfo>,
}

impl<V: Vehicle> Slot<V> {
    fn new(env: WaypointEnv<V>, rng: ChaCha8Rng) -> Self {
        Slot {
            env,
            rng,
            pending_reset: false,
            final_obs: vec![0.0; V::OBS_DIM],
            final_info: None,
        }
    }
}

/// The envs of one thread.
struct Envs<V: Vehicle> {
    slots: Vec<Slot<V>>,
    autoreset: AutoReset,
}

impl<V: Vehicle> Member<()> for Slot<V> {
    fn step(&mut self, _: &(), action: &[f64]) -> Stepped {
        let r = self.env.step_lenient(action);
        Stepped {
            reward: r.reward,
            done: r.done(),
            truncated: r.truncated,
            end: r.end,
        }
    }

    fn summary(&self, _: &(), stepped: &Stepped) -> EpisodeSummary {
        let info = self.env.current_info();
        EpisodeSummary {
            episode_return: info.episode_return,
            length: info.steps,
            success: info.completion_time.is_some(),
            t_end: info.t,
            path_length: info.path_length,
            truncated: stepped.truncated,
            end_reason: stepped.end,
            drawn: self.env.drawn(),
        }
    }

    fn keep_final(&mut self) {
        self.final_obs.copy_from_slice(self.env.obs());
        self.final_info = Some(self.env.current_info());
    }

    fn reset(&mut self, _: &()) {
        reset_slot(self);
    }

    fn observe(&self, _: &(), out: &mut [f64]) {
        out.copy_from_slice(self.env.obs());
    }

    fn pending_reset(&mut self) -> Option<&mut bool> {
        Some(&mut self.pending_reset)
    }
}

impl<V: Vehicle> Envs<V> {
    fn reset(&mut self, obs: &mut [f64]) {
        for (slot, o) in self.slots.iter_mut().zip(obs.chunks_exact_mut(V::OBS_DIM)) {
            slot.pending_reset = false;
            o.copy_from_slice(reset_slot(slot));
        }
    }

    #[inline]
    fn step(&mut self, actions: &[f64], out: Out<'_>) {
        step_all(
            &mut self.slots,
            &(),
            self.autoreset,
            actions,
            (V::OBS_DIM, V::ACTION_DIM),
            out,
        );
    }
}

/// The workers' chunks, locked (they are idle between commands). A free function, so that the
/// caller can hold them next to a mutable borrow of its local envs.
fn lock_chunks<V: Vehicle>(workers: &[Worker<V>]) -> Vec<MutexGuard<'_, Chunk<V>>> {
    workers.iter().map(|w| lock(&w.chunk)).collect()
}

/// Every env in index order, mutable: the caller's, then each worker's (chunks locked by
/// [`lock_chunks`]).
fn slots_mut<'a, 'g, V: Vehicle>(
    local: &'a mut Envs<V>,
    chunks: &'a mut [MutexGuard<'g, Chunk<V>>],
) -> impl Iterator<Item = &'a mut Slot<V>> + use<'a, 'g, V> {
    local
        .slots
        .iter_mut()
        .chain(chunks.iter_mut().flat_map(|c| c.envs.slots.iter_mut()))
}

/// Every env in index order, as [`slots_mut`] but shared.
fn slots<'a, 'g, V: Vehicle>(
    local: &'a Envs<V>,
    chunks: &'a [MutexGuard<'g, Chunk<V>>],
) -> impl Iterator<Item = &'a Slot<V>> + use<'a, 'g, V> {
    local
        .slots
        .iter()
        .chain(chunks.iter().flat_map(|c| c.envs.slots.iter()))
}

fn reset_slot<V: Vehicle>(slot: &mut Slot<V>) -> &[f64] {
    // The config was validated and a first reset succeeded at construction; a generator then
    // draws a zero-length segment with probability 0 (16 redraws are tried).
    slot.env
        .reset_from(&mut slot.rng)
        .expect("reset of a validated environment config cannot fail")
}

/// Tag and version of a saved [`VecEnv`] state.
const STATE_FORMAT: &str = "flyonic-vec-env";
const STATE_VERSION: u32 = 1;

/// The saved state of a [`VecEnv`] (JSON, in the checkpoint's metadata).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedVecEnv {
    format: String,
    version: u32,
    /// Env kind (`quadrotor3d`, `vtol2d`, `office`).
    env: String,
    envs: Vec<SavedSlot>,
}

/// One env of a [`SavedVecEnv`]: its RNG stream (position included) and its episode.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedSlot {
    rng: ChaCha8Rng,
    episode: EpisodeState,
    /// Next-step mode: the episode has ended and the next step resets (absent: false; the trainer
    /// steps in same-step mode, where it never is).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pending_reset: bool,
}

/// The envs of a worker thread with their own input/output buffers.
struct Chunk<V: Vehicle> {
    envs: Envs<V>,
    actions: Vec<f64>,
    obs: Vec<f64>,
    rewards: Vec<f64>,
    dones: Vec<bool>,
    truncated: Vec<bool>,
    finished: Vec<EpisodeSummary>,
}

impl<V: Vehicle> Chunk<V> {
    fn run(&mut self, cmd: u64) {
        if cmd == CMD_RESET {
            self.envs.reset(&mut self.obs);
        } else {
            let out = Out {
                obs: &mut self.obs,
                rewards: &mut self.rewards,
                dones: &mut self.dones,
                truncated: &mut self.truncated,
                finished: &mut self.finished,
            };
            self.envs.step(&self.actions, out);
        }
    }
}

/// What the workers are asked to do.
const CMD_STEP: u64 = 0;
const CMD_RESET: u64 = 1;

struct Shared {
    /// Incremented once per command.
    epoch: AtomicU64,
    command: AtomicU64,
    finished_workers: AtomicUsize,
    workers: usize,
    /// The thread waiting for the workers (the caller of the current command).
    waiter: Mutex<Option<std::thread::Thread>>,
    stop: AtomicBool,
}

/// A worker: its thread and the chunk it steps.
struct Worker<V: Vehicle> {
    chunk: Arc<Mutex<Chunk<V>>>,
    /// The last command (epoch) somebody took on for this chunk: the worker, or the calling
    /// thread when it is done with its own envs before the worker woke up.
    claim: Arc<AtomicU64>,
    /// Index of its first env.
    start: usize,
    handle: JoinHandle<()>,
}

/// Busy-wait iterations before a thread parks (a few µs): long enough to catch the next command
/// of a busy training loop, short enough not to steal a core on an oversubscribed machine.
const SPIN: u32 = 2_000;

/// Run command `epoch` on `chunk` unless somebody else has taken it on; count it as finished.
/// Returns whether this call ran it.
fn take_on<V: Vehicle>(shared: &Shared, chunk: &Mutex<Chunk<V>>, claim: &AtomicU64, epoch: u64) -> bool {
    // fetch_max never moves the claim back, so a worker that wakes up late for an old command
    // cannot reopen a newer one.
    if claim.fetch_max(epoch, Ordering::AcqRel) >= epoch {
        return false;
    }
    lock(chunk).run(shared.command.load(Ordering::Acquire));
    shared.finished_workers.fetch_add(1, Ordering::AcqRel);
    true
}

fn worker_loop<V: Vehicle>(shared: Arc<Shared>, chunk: Arc<Mutex<Chunk<V>>>, claim: Arc<AtomicU64>) {
    let mut seen = 0u64;
    loop {
        let mut spins = 0u32;
        loop {
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            if shared.epoch.load(Ordering::Acquire) != seen {
                break;
            }
            if spins < SPIN {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::park();
            }
        }
        seen = shared.epoch.load(Ordering::Acquire);
        if take_on(&shared, &chunk, &claim, seen)
            && shared.finished_workers.load(Ordering::Acquire) == shared.workers
        {
            if let Some(t) = lock(&shared.waiter).as_ref() {
                t.unpark();
            }
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A worker panicking inside a step would poison the chunk; the data is still consistent per
    // env (each env is stepped by one thread), so recover the guard.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The vectorised environment.
pub struct VecEnv<V: Vehicle> {
    n: usize,
    /// Envs 0..local_len, stepped by the calling thread directly on the caller's buffers.
    local: Envs<V>,
    workers: Vec<Worker<V>>,
    shared: Arc<Shared>,
    finished: Vec<EpisodeSummary>,
}

impl<V: Vehicle> VecEnv<V> {
    /// About how many bytes `n_envs` envs of `proto` take: the envs with their heap, each one's
    /// final observation, the per-thread observation, action and reward buffers and two flags,
    /// and the finished-episode list.
    fn bytes_for(proto: &WaypointEnv<V>, n_envs: usize) -> u64 {
        let per_env = std::mem::size_of::<Slot<V>>()
            + proto.heap_bytes()
            + (2 * V::OBS_DIM + V::ACTION_DIM + 1) * std::mem::size_of::<f64>()
            + 2
            + std::mem::size_of::<EpisodeSummary>();
        (n_envs as u64).saturating_mul(per_env as u64)
    }

    /// `n_envs` environments of `cfg`, env i seeded with stream i of `seed`, stepped on exactly
    /// `threads` threads (≥ 1, at most `n_envs`). Every env is reset once here (which also
    /// checks that the config yields a valid course). Memory for them all is made sure of first
    /// ([`crate::error::ensure_memory`]): too many envs for this process is an
    /// [`Error::OutOfMemory`] naming `num_envs`, not an abort.
    pub fn new(cfg: &EnvConfig, n_envs: usize, seed: u64, threads: usize) -> Result<Self> {
        if n_envs == 0 {
            return Err(Error::invalid("n_envs", n_envs, "must be >= 1"));
        }
        if threads == 0 || threads > n_envs {
            return Err(Error::invalid(
                "threads",
                threads,
                format!("must be in 1..={n_envs} (one env per thread at least)"),
            ));
        }
        let proto = WaypointEnv::<V>::new(cfg)?;
        crate::error::ensure_memory(Self::bytes_for(&proto, n_envs), "num_envs", n_envs)?;
        let len = |t: usize| n_envs / threads + usize::from(t < n_envs % threads);
        // The envs of each thread, built in index order straight into that thread's list.
        let mut chunks = Vec::with_capacity(threads);
        let mut i = 0;
        for t in 0..threads {
            let mut slots = Vec::with_capacity(len(t));
            for _ in 0..len(t) {
                let mut slot = Slot::new(proto.clone(), env_rng(seed, i));
                slot.env.reset_from(&mut slot.rng)?;
                // Start again from the beginning of the stream so that reset_all draws the first course.
                slot.rng = env_rng(seed, i);
                slots.push(slot);
                i += 1;
            }
            chunks.push(slots);
        }
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            command: AtomicU64::new(CMD_STEP),
            finished_workers: AtomicUsize::new(0),
            workers: threads - 1,
            waiter: Mutex::new(None),
            stop: AtomicBool::new(false),
        });
        let mut rest = chunks.into_iter();
        let local = Envs {
            slots: rest.next().unwrap_or_default(),
            autoreset: AutoReset::SameStep,
        };
        let mut start = len(0);
        let mut workers = Vec::with_capacity(threads - 1);
        // Every worker passes this barrier once its thread has started (thread start-up allocates,
        // e.g. the native thread name), so no allocation can happen later inside `step`.
        let started = Arc::new(std::sync::Barrier::new(threads));
        for t in 1..threads {
            let envs = Envs {
                slots: rest.next().unwrap_or_default(),
                autoreset: AutoReset::SameStep,
            };
            let k = envs.slots.len();
            let chunk = Arc::new(Mutex::new(Chunk {
                envs,
                actions: vec![0.0; k * V::ACTION_DIM],
                obs: vec![0.0; k * V::OBS_DIM],
                rewards: vec![0.0; k],
                dones: vec![false; k],
                truncated: vec![false; k],
                finished: Vec::with_capacity(k),
            }));
            let claim = Arc::new(AtomicU64::new(0));
            let (s, c, cl, b) = (
                Arc::clone(&shared),
                Arc::clone(&chunk),
                Arc::clone(&claim),
                Arc::clone(&started),
            );
            let handle = std::thread::Builder::new()
                .name(format!("flyonic-env-{t}"))
                .spawn(move || {
                    b.wait();
                    worker_loop::<V>(s, c, cl)
                })
                .map_err(|e| Error::Other(format!("cannot start env worker thread {t}: {e}")))?;
            workers.push(Worker {
                chunk,
                claim,
                start,
                handle,
            });
            start += k;
        }
        started.wait();
        Ok(VecEnv {
            n: n_envs,
            local,
            workers,
            shared,
            finished: Vec::with_capacity(n_envs),
        })
    }

    /// Number of threads that step the envs.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Choose the auto-reset mode (default [`AutoReset::SameStep`]). Takes effect from the next
    /// step; an env already waiting for its next-step reset still gets it.
    pub fn set_autoreset(&mut self, mode: AutoReset) {
        self.local.autoreset = mode;
        for w in &self.workers {
            lock(&w.chunk).envs.autoreset = mode;
        }
    }

    /// Restart the RNG stream of every env: env i draws from [`env_rng`]`(seed, i)` from now on
    /// (the next reset, [`VecEnvironment::reset_all`] or auto-reset, draws its first course).
    pub fn reseed(&mut self, seed: u64) {
        let mut chunks = lock_chunks(&self.workers);
        for (i, slot) in slots_mut(&mut self.local, &mut chunks).enumerate() {
            slot.rng = env_rng(seed, i);
        }
    }

    /// `f` of env `i` as it is between steps (for rendering one env of the vector env); `None` for
    /// `i >= num_envs`.
    pub fn inspect<R>(&self, i: usize, f: impl FnOnce(&dyn Environment) -> R) -> Option<R> {
        let chunks = lock_chunks(&self.workers);
        let found = slots(&self.local, &chunks).nth(i).map(|s| f(&s.env));
        found
    }

    /// Write the `info` of every env after the last step or reset into `infos` (an env reset in
    /// that step: its new episode's), and for each env flagged in `ended` the observation and
    /// `info` after the last step of its last ended episode into its row of `final_obs` and
    /// `final_infos` (rows of the other envs are left as they are; an env that has not ended an
    /// episode yet gets its current ones). Panics unless `infos`, `ended` and `final_infos` hold
    /// N entries and `final_obs` N × obs_dim.
    pub fn write_infos(
        &self,
        infos: &mut [StepInfo],
        ended: &[bool],
        final_obs: &mut [f64],
        final_infos: &mut [StepInfo],
    ) {
        let (n, od) = (self.n, V::OBS_DIM);
        assert!(
            infos.len() == n && ended.len() == n && final_infos.len() == n && final_obs.len() == n * od,
            "write_infos: buffers must hold num_envs entries (final_obs: num_envs × obs_dim)"
        );
        let mut fill = |i: usize, slot: &Slot<V>| {
            let info = slot.env.current_info();
            infos[i] = info;
            if ended[i] {
                let (o, fi) = match slot.final_info {
                    Some(fi) => (&slot.final_obs[..], fi),
                    None => (slot.env.obs(), info),
                };
                final_obs[i * od..(i + 1) * od].copy_from_slice(o);
                final_infos[i] = fi;
            }
        };
        for (i, slot) in self.local.slots.iter().enumerate() {
            fill(i, slot);
        }
        // One chunk locked at a time, no Vec of guards: the Python env calls this every step.
        for w in &self.workers {
            for (k, slot) in lock(&w.chunk).envs.slots.iter().enumerate() {
                fill(w.start + k, slot);
            }
        }
    }

    /// The env kind's name (every env has the same config).
    fn kind_name(&self) -> &'static str {
        use crate::env::environment::Environment;
        self.local.slots[0].env.config().env.name()
    }

    /// Hand `cmd` to the workers (their inputs are in place); returns its epoch.
    fn signal(&self, cmd: u64) -> u64 {
        let sh = &self.shared;
        *lock(&sh.waiter) = Some(std::thread::current());
        sh.finished_workers.store(0, Ordering::Release);
        sh.command.store(cmd, Ordering::Release);
        let epoch = sh.epoch.fetch_add(1, Ordering::AcqRel) + 1;
        for w in &self.workers {
            w.handle.thread().unpark();
        }
        epoch
    }

    /// Finish command `epoch`: run the chunks no worker has taken on yet on this thread (a busy
    /// machine may not schedule a worker in time), then wait for the rest (the last worker to
    /// finish unparks us). Each chunk runs exactly once, so results do not depend on who ran it.
    fn finish(&self, epoch: u64) {
        for w in &self.workers {
            take_on(&self.shared, &w.chunk, &w.claim, epoch);
        }
        let mut spins = 0u32;
        while self.shared.finished_workers.load(Ordering::Acquire) < self.workers.len() {
            if spins < SPIN {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::park();
            }
        }
    }
}

impl<V: Vehicle> std::fmt::Debug for VecEnv<V> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("num_envs", &self.n)
            .field("threads", &self.threads())
            .finish_non_exhaustive()
    }
}

impl<V: Vehicle> Drop for VecEnv<V> {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        for w in self.workers.drain(..) {
            w.handle.thread().unpark();
            let _ = w.handle.join();
        }
    }
}

impl<V: Vehicle> VecEnvironment for VecEnv<V> {
    fn num_envs(&self) -> usize {
        self.n
    }

    fn obs_dim(&self) -> usize {
        V::OBS_DIM
    }

    fn action_dim(&self) -> usize {
        V::ACTION_DIM
    }

    fn reset_all(&mut self, obs: &mut [f64]) {
        let od = V::OBS_DIM;
        assert_eq!(
            obs.len(),
            self.n * od,
            "reset_all: obs buffer must hold num_envs × obs_dim values"
        );
        let epoch = self.signal(CMD_RESET);
        let k = self.local.slots.len();
        self.local.reset(&mut obs[..k * od]);
        self.finish(epoch);
        for w in &self.workers {
            let c = lock(&w.chunk);
            obs[w.start * od..w.start * od + c.obs.len()].copy_from_slice(&c.obs);
        }
    }

    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    ) {
        let (n, od, ad) = (self.n, V::OBS_DIM, V::ACTION_DIM);
        assert_eq!(
            actions.len(),
            n * ad,
            "step: actions must hold num_envs × action_dim values"
        );
        assert_eq!(obs.len(), n * od, "step: obs must hold num_envs × obs_dim values");
        assert!(
            rewards.len() == n && dones.len() == n && truncated.len() == n,
            "step: rewards, dones and truncated must hold num_envs values"
        );
        let mut epoch = 0;
        if !self.workers.is_empty() {
            for w in &self.workers {
                let mut c = lock(&w.chunk);
                let k = c.rewards.len();
                c.actions
                    .copy_from_slice(&actions[w.start * ad..(w.start + k) * ad]);
            }
            epoch = self.signal(CMD_STEP);
        }
        let k = self.local.slots.len();
        self.local.step(
            &actions[..k * ad],
            Out {
                obs: &mut obs[..k * od],
                rewards: &mut rewards[..k],
                dones: &mut dones[..k],
                truncated: &mut truncated[..k],
                finished: &mut self.finished,
            },
        );
        if self.workers.is_empty() {
            return;
        }
        self.finish(epoch);
        for w in &self.workers {
            let mut c = lock(&w.chunk);
            let (s, k) = (w.start, c.rewards.len());
            obs[s * od..(s + k) * od].copy_from_slice(&c.obs);
            rewards[s..s + k].copy_from_slice(&c.rewards);
            dones[s..s + k].copy_from_slice(&c.dones);
            truncated[s..s + k].copy_from_slice(&c.truncated);
            self.finished.append(&mut c.finished);
        }
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        out.append(&mut self.finished);
    }

    fn course_ahead(&self, m: usize, out: &mut [f64]) -> bool {
        let w = 3 * m + 1;
        assert_eq!(
            out.len(),
            self.n * w,
            "course_ahead: out must hold num_envs × (3m + 1) values"
        );
        let chunks = lock_chunks(&self.workers);
        for (s, o) in slots(&self.local, &chunks).zip(out.chunks_exact_mut(w)) {
            s.env.course().course_ahead(m, o);
        }
        true
    }

    /// Every env's RNG stream and episode in progress, in env order (independent of the thread
    /// count). Summaries not yet drained are not part of it.
    fn save_state(&self) -> Option<serde_json::Value> {
        let chunks = lock_chunks(&self.workers);
        let envs = slots(&self.local, &chunks)
            .map(|s| SavedSlot {
                rng: s.rng.clone(),
                episode: s.env.save_episode(),
                pending_reset: s.pending_reset,
            })
            .collect();
        let saved = SavedVecEnv {
            format: STATE_FORMAT.into(),
            version: STATE_VERSION,
            env: self.kind_name().into(),
            envs,
        };
        // Cannot fail: every field is a number, string, bool or sequence (non-finite f64 are strings).
        serde_json::to_value(&saved).ok()
    }

    /// Restore a state from [`VecEnvironment::save_state`] of a `VecEnv` of the same config and
    /// env count (the thread count may differ). Every env is checked before any is changed, so on
    /// error (naming what mismatched) the envs are as before.
    fn load_state(&mut self, state: &serde_json::Value) -> Result<()> {
        let saved = SavedVecEnv::deserialize(state)
            .map_err(|e| Error::Other(format!("the saved flight environment state does not parse: {e}")))?;
        if saved.format != STATE_FORMAT || saved.version != STATE_VERSION {
            return Err(Error::invalid(
                "env_state.format",
                format!("{} v{}", saved.format, saved.version),
                format!("this build reads {STATE_FORMAT} v{STATE_VERSION}"),
            ));
        }
        let kind = self.kind_name();
        if saved.env != kind {
            return Err(Error::invalid(
                "env_state.env",
                format!("\"{}\"", saved.env),
                format!("this run trains env = \"{kind}\" (a state of another environment)"),
            ));
        }
        if saved.envs.len() != self.n {
            return Err(Error::invalid(
                "env_state.envs",
                format!("{} envs", saved.envs.len()),
                format!("this vectorised env has {} envs", self.n),
            ));
        }
        let mut chunks = lock_chunks(&self.workers);
        let mut restored = Vec::with_capacity(self.n);
        for (i, (slot, s)) in slots_mut(&mut self.local, &mut chunks)
            .zip(saved.envs)
            .enumerate()
        {
            let mut env = slot.env.clone();
            env.load_episode(&s.episode, &format!("env_state.envs[{i}].episode"))?;
            let mut new = Slot::new(env, s.rng);
            new.pending_reset = s.pending_reset;
            restored.push((slot, new));
        }
        for (slot, new) in restored {
            *slot = new;
        }
        Ok(())
    }
}

/// Count of each end reason over finished episodes (for reports).
pub fn count_reasons(summaries: &[EpisodeSummary]) -> Vec<(EndReason, usize)> {
    let mut counts: Vec<(EndReason, usize)> = Vec::new();
    for s in summaries {
        if let Some(r) = s.end_reason {
            match counts.iter_mut().find(|(k, _)| *k == r) {
                Some((_, c)) => *c += 1,
                None => counts.push((r, 1)),
            }
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Environment, Quadrotor, Quadrotor3d};

    #[test]
    fn more_envs_than_memory_is_an_error_naming_num_envs_not_an_abort() {
        let cfg = EnvConfig::default_for(crate::env::EnvKind::Quadrotor3d);
        let n = 1usize << 50;
        match VecEnv::<Quadrotor>::new(&cfg, n, 0, 1) {
            Err(e @ Error::OutOfMemory { .. }) => {
                assert!(
                    e.to_string()
                        .starts_with(&format!("invalid num_envs = {n}: needs about")),
                    "{e}"
                )
            }
            Err(e) => panic!("another error: {e}"),
            Ok(_) => panic!("2^50 envs were built"),
        }
    }

    /// Near-hover thrust that differs per env and step, so that episodes end at different steps.
    fn action(i: usize, t: usize) -> [f64; 4] {
        let a = |k: usize| 1.63 + 0.02 * ((i + t + k) % 7) as f64;
        [a(0), a(1), a(2), a(3)]
    }

    /// Both modes against hand-driven single envs on the same streams, with the envs split over
    /// two threads: next-step mode returns the final observation in the ending step and resets
    /// in the next one (reward 0, not done, the action unused); same-step mode resets at once and
    /// keeps the final observation and info aside.
    #[test]
    fn autoreset_modes_match_single_envs() {
        let cfg = EnvConfig::quadrotor3d();
        let (n, seed, od) = (4, 17, 21);
        for mode in [AutoReset::NextStep, AutoReset::SameStep] {
            let mut venv = VecEnv::<Quadrotor>::new(&cfg, n, 99, 2).unwrap();
            venv.set_autoreset(mode);
            venv.reseed(seed);
            let mut singles: Vec<(Quadrotor3d, ChaCha8Rng)> = (0..n)
                .map(|i| (Quadrotor3d::new(&cfg).unwrap(), env_rng(seed, i)))
                .collect();
            let mut obs = vec![0.0; n * od];
            venv.reset_all(&mut obs);
            for (i, (e, rng)) in singles.iter_mut().enumerate() {
                assert_eq!(&obs[i * od..(i + 1) * od], e.reset(rng).unwrap());
            }
            let (mut r, mut d, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let mut pending = vec![false; n];
            let blank = singles[0].0.info();
            let (mut infos, mut final_infos) = (vec![blank; n], vec![blank; n]);
            let mut final_obs = vec![0.0; n * od];
            let mut ends = 0;
            for t in 0..600 {
                let actions: Vec<f64> = (0..n).flat_map(|i| action(i, t)).collect();
                venv.step(&actions, &mut obs, &mut r, &mut d, &mut tr);
                venv.write_infos(&mut infos, &d, &mut final_obs, &mut final_infos);
                for (i, (e, rng)) in singles.iter_mut().enumerate() {
                    let row = &obs[i * od..(i + 1) * od];
                    if pending[i] {
                        pending[i] = false;
                        assert_eq!(row, e.reset(rng).unwrap());
                        assert!(r[i] == 0.0 && !d[i] && !tr[i]);
                        continue;
                    }
                    let s = e.step(&action(i, t)).unwrap();
                    assert_eq!(
                        (s.reward, s.done(), s.truncated),
                        (r[i], d[i], tr[i]),
                        "env {i} step {t}"
                    );
                    if !s.done() {
                        assert_eq!(row, s.obs);
                        assert_eq!(infos[i], s.info);
                        continue;
                    }
                    ends += 1;
                    let (final_o, final_i) = (s.obs.to_vec(), s.info);
                    assert_eq!(&final_obs[i * od..(i + 1) * od], &final_o[..]);
                    assert_eq!(final_infos[i], final_i);
                    match mode {
                        AutoReset::NextStep => {
                            assert_eq!(row, &final_o[..]);
                            pending[i] = true;
                        }
                        AutoReset::SameStep => assert_eq!(row, e.reset(rng).unwrap()),
                    }
                }
            }
            assert!(ends >= n, "{mode:?}: {ends} episodes ended");
        }
    }
}
