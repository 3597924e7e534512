//! `cqlarm._cqlarm`: the Rust core seen from Python. It only converts: the environment is
//! `cqlarm::env`, the physics case `cqlarm::simulate`, the sweep `cqlarm::sweep`, the code the
//! command line runs. The Python package `cqlarm` (beside this crate) puts gymnasium's face on it.
//!
//! The environment's outputs are numpy arrays allocated once, at construction, and written in
//! place by every `reset` and `step` (no copy a step): a caller that keeps one across steps
//! must copy it. Every step runs with the GIL released, on the environment's own rayon pool.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use cqlarm::env::{self, Autoreset, EnvError, Info, Out, TaskChoice, OBS};
use cqlarm::experiment::{Experiment, ExperimentError, Overrides, Scale};
use cqlarm::memory::{filled, OutOfMemory};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An experiment error in Python's words: the command line's `--set KEY=VALUE` is the
/// `set={KEY: VALUE}` argument here, and the sensor noise its own argument.
fn experiment_error(e: ExperimentError) -> PyErr {
    value_error(match e {
        ExperimentError::NoSuchParameter { key } => format!("set: no such parameter {key:?} (the names are those of env.experiment)"),
        ExperimentError::BadValue { key, value, message } if key == "learner.sensor_noise" => format!("sensor_noise={value}: {message}"),
        ExperimentError::BadValue { key, value, message } => format!("set={{{key:?}: {value}}}: {message}"),
        ExperimentError::NotKeyValue(text) => format!("set: {text:?} is not a parameter and a value"),
        other => other.to_string(),
    })
}

fn threads_error(e: cqlarm::threads::ThreadsError) -> PyErr {
    match e {
        cqlarm::threads::ThreadsError::Range(_) => value_error(e),
        cqlarm::threads::ThreadsError::Start { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A request for memory that cannot be met: Python's `MemoryError`, naming it and its size.
fn memory_error(e: OutOfMemory) -> PyErr {
    PyMemoryError::new_err(e.to_string())
}

fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::Finished { .. } | EnvError::NotReset { .. } => PyRuntimeError::new_err(e.to_string()),
        EnvError::Experiment(e) => experiment_error(e),
        EnvError::Memory(e) => memory_error(e),
        other => value_error(other),
    }
}

/// A new 1-d numpy array of `len` zeros, allocated fallibly (numpy's own allocation would
/// take the process down where the memory is not there).
fn zeros<'py, T: numpy::Element + Clone + Default>(py: Python<'py>, what: &str, len: usize) -> PyResult<Bound<'py, PyArray1<T>>> {
    Ok(PyArray1::from_vec(py, filled(what, len, T::default()).map_err(memory_error)?))
}

/// [`zeros`] of shape (rows, cols).
fn zeros2<'py, T: numpy::Element + Clone + Default>(
    py: Python<'py>,
    what: &str,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let len = rows.checked_mul(cols).ok_or_else(|| memory_error(OutOfMemory { what: what.into(), bytes: rows as u128 * cols as u128 }))?;
    zeros(py, what, len)?.reshape([rows, cols])
}

/// The experiment an environment takes its arm, world, rewards, step limits, action set and
/// sensor noise from: `base` (a manifest's experiment as JSON, e.g. a learner's) or the
/// paper's baseline, with a world file, the sensor noise and `KEY=VALUE` overrides.
fn experiment(base: Option<&str>, world: Option<PathBuf>, sensor_noise: Option<f32>, sets: Vec<String>) -> Result<Experiment, PyErr> {
    let mut exp = match base {
        Some(json) => serde_json::from_str(json).map_err(|e| value_error(format!("experiment: {e}")))?,
        None => Experiment::baseline(Scale::Paper),
    };
    let mut sets = sets;
    if let Some(sigma) = sensor_noise {
        sets.insert(0, format!("learner.sensor_noise={sigma}"));
    }
    Overrides { world, sets, ..Default::default() }.apply(&mut exp).map_err(experiment_error)?;
    exp.validate().map_err(|e| value_error(format!("experiment: {e}")))?;
    Ok(exp)
}

/// The per-lane info arrays of one kind (the step's or the final one).
struct InfoArrays {
    event: Py<PyArray1<u8>>,
    stage: Py<PyArray1<u8>>,
    task: Py<PyArray1<u8>>,
    success: Py<PyArray1<bool>>,
    labels: Py<PyArray1<u8>>,
}

impl InfoArrays {
    fn new(py: Python<'_>, n: usize, what: &str) -> PyResult<Self> {
        Ok(InfoArrays {
            event: zeros(py, what, n)?.unbind(),
            stage: zeros(py, what, n)?.unbind(),
            task: zeros(py, what, n)?.unbind(),
            success: zeros(py, what, n)?.unbind(),
            labels: zeros(py, what, n)?.unbind(),
        })
    }
}

/// A write borrow of a persistent output array, for the length of a call.
macro_rules! borrow {
    ($py:expr, $array:expr) => {
        $array.bind($py).try_readwrite().map_err(|e| PyRuntimeError::new_err(format!("an output array is borrowed elsewhere: {e}")))?
    };
}

/// The batched arm: `num_envs` lanes of the Rust core's `cqlarm::env::VecEnv`.
#[pyclass(module = "cqlarm._cqlarm", name = "VecEnv")]
struct VecEnv {
    env: env::VecEnv,
    pool: rayon::ThreadPool,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    info: InfoArrays,
    final_obs: Py<PyArray2<f32>>,
    final_mask: Py<PyArray1<bool>>,
    final_info: InfoArrays,
    /// The renderer, made at the first `render` (or again for another size).
    frames: Option<env::Frames>,
    /// The frames' width and height when `render` is given none.
    frame_size: [u32; 2],
}

fn autoreset(mode: &str) -> PyResult<Autoreset> {
    match mode {
        "NextStep" | "next_step" | "NEXT_STEP" => Ok(Autoreset::NextStep),
        "SameStep" | "same_step" | "SAME_STEP" => Ok(Autoreset::SameStep),
        "Disabled" | "disabled" | "DISABLED" => Ok(Autoreset::Disabled),
        other => Err(value_error(format!("unknown autoreset mode {other:?}: NextStep, SameStep or Disabled"))),
    }
}

fn choice(task: Option<u8>, weights: Option<Vec<f64>>) -> PyResult<TaskChoice> {
    match (task, weights) {
        // The core checks the index (cqlarm::env::VecEnv::new).
        (Some(t), None) => Ok(TaskChoice::Fixed(t)),
        (None, Some(w)) => TaskChoice::sampled(&w).map_err(env_error),
        _ => Err(value_error("give either a task index or task weights")),
    }
}

impl VecEnv {
    /// Runs `f` on the environment and the output slices, with the GIL released and on the pool.
    fn with_out<R: Send>(&mut self, py: Python<'_>, f: impl FnOnce(&mut env::VecEnv, Out<'_>) -> R + Send) -> PyResult<R> {
        let (mut obs, mut reward, mut terminated, mut truncated) =
            (borrow!(py, self.obs), borrow!(py, self.reward), borrow!(py, self.terminated), borrow!(py, self.truncated));
        let (mut event, mut stage, mut task, mut success) =
            (borrow!(py, self.info.event), borrow!(py, self.info.stage), borrow!(py, self.info.task), borrow!(py, self.info.success));
        let mut labels = borrow!(py, self.info.labels);
        let (mut final_obs, mut final_mask) = (borrow!(py, self.final_obs), borrow!(py, self.final_mask));
        let fi = &self.final_info;
        let (mut f_event, mut f_stage, mut f_task, mut f_success) =
            (borrow!(py, fi.event), borrow!(py, fi.stage), borrow!(py, fi.task), borrow!(py, fi.success));
        let mut f_labels = borrow!(py, fi.labels);
        let out = Out {
            obs: obs.as_slice_mut().map_err(value_error)?,
            reward: reward.as_slice_mut().map_err(value_error)?,
            terminated: terminated.as_slice_mut().map_err(value_error)?,
            truncated: truncated.as_slice_mut().map_err(value_error)?,
            info: Info {
                event: event.as_slice_mut().map_err(value_error)?,
                stage: stage.as_slice_mut().map_err(value_error)?,
                task: task.as_slice_mut().map_err(value_error)?,
                success: success.as_slice_mut().map_err(value_error)?,
                labels: labels.as_slice_mut().map_err(value_error)?,
            },
            final_obs: final_obs.as_slice_mut().map_err(value_error)?,
            final_mask: final_mask.as_slice_mut().map_err(value_error)?,
            final_info: Info {
                event: f_event.as_slice_mut().map_err(value_error)?,
                stage: f_stage.as_slice_mut().map_err(value_error)?,
                task: f_task.as_slice_mut().map_err(value_error)?,
                success: f_success.as_slice_mut().map_err(value_error)?,
                labels: f_labels.as_slice_mut().map_err(value_error)?,
            },
        };
        let (env, pool) = (&mut self.env, &self.pool);
        Ok(py.detach(move || pool.install(move || f(env, out))))
    }
}

#[pymethods]
impl VecEnv {
    /// VecEnv(num_envs, task=None, weights=None, autoreset="NextStep", sensor_noise=None,
    /// world=None, sets=[], threads=None, experiment_json=None, frame_size=(256, 256)):
    /// every size is checked here, and the buffers are allocated fallibly (`MemoryError`).
    #[new]
    #[pyo3(signature = (
        num_envs, task=None, weights=None, autoreset="NextStep", sensor_noise=None, world=None, sets=Vec::new(), threads=None,
        experiment_json=None, frame_size=(256, 256)
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: i64,
        task: Option<u8>,
        weights: Option<Vec<f64>>,
        autoreset: &str,
        sensor_noise: Option<f32>,
        world: Option<PathBuf>,
        sets: Vec<String>,
        threads: Option<usize>,
        experiment_json: Option<String>,
        frame_size: (u32, u32),
    ) -> PyResult<Self> {
        if num_envs < 1 {
            return Err(value_error(format!("num_envs must be at least 1, got {num_envs}")));
        }
        let n = num_envs as usize;
        if n > 1 << 24 {
            return Err(value_error(format!("num_envs {n} is more than the limit of {}", 1 << 24)));
        }
        let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |t| t.get()));
        let frame_size = [frame_size.0, frame_size.1];
        cqlarm::render::Style { size: frame_size, ..Default::default() }
            .check()
            .map_err(|e| value_error(format!("render_width × render_height: {e}")))?;
        if let Some(sigma) = sensor_noise.filter(|s| !s.is_finite()) {
            return Err(value_error(format!("sensor_noise must be a finite σ of at least 0, got {sigma}")));
        }
        let mode = self::autoreset(autoreset)?;
        let choice = choice(task, weights)?;
        let exp = experiment(experiment_json.as_deref(), world, sensor_noise, sets)?;
        let env = env::VecEnv::new(&exp, n, choice, mode, threads).map_err(env_error)?;
        let pool = cqlarm::threads::pool(threads).map_err(threads_error)?;
        // All the output arrays' bytes, as the one request they are.
        let bytes = n as u128 * (2 * OBS * 4 + 4 + 2 + 1 + 2 * 4) as u128;
        let too_many = |_| memory_error(OutOfMemory { what: format!("the output arrays of {n} envs"), bytes });
        let what = "";
        Ok(VecEnv {
            env,
            pool,
            obs: zeros2(py, what, n, OBS).map_err(too_many)?.unbind(),
            reward: zeros(py, what, n).map_err(too_many)?.unbind(),
            terminated: zeros(py, what, n).map_err(too_many)?.unbind(),
            truncated: zeros(py, what, n).map_err(too_many)?.unbind(),
            info: InfoArrays::new(py, n, what).map_err(too_many)?,
            final_obs: zeros2(py, what, n, OBS).map_err(too_many)?.unbind(),
            final_mask: zeros(py, what, n).map_err(too_many)?.unbind(),
            final_info: InfoArrays::new(py, n, what).map_err(too_many)?,
            frames: None,
            frame_size,
        })
    }

    /// render(env_ids) -> a new (len(env_ids), height, width, 3) uint8 array at the
    /// constructor's frame size: each env's frame now (`cqlarm::render`), its end-effector's
    /// trail over the frames rendered since its trial began. Allocated fallibly (`MemoryError`).
    fn render<'py>(&mut self, py: Python<'py>, env_ids: Vec<i64>) -> PyResult<Bound<'py, numpy::PyArray4<u8>>> {
        let n = self.env.len();
        if let Some(&bad) = env_ids.iter().find(|&&i| i < 0 || i as usize >= n) {
            return Err(value_error(format!("env id {bad} out of range 0..{n}")));
        }
        let [width, height] = self.frame_size;
        if self.frames.is_none() {
            let style = cqlarm::render::Style { size: self.frame_size, ..Default::default() };
            self.frames = Some(env::Frames::new(&self.env, style).map_err(|e| match e {
                env::FramesError::Memory(e) => memory_error(e),
                other => value_error(other),
            })?);
        }
        let frames = self.frames.as_mut().expect("made above");
        let one = (width * height * 3) as usize;
        let what = format!("{} frames of {width} × {height} pixels", env_ids.len());
        let mut pixels = filled(&what, one * env_ids.len(), 0u8).map_err(memory_error)?;
        for (k, &i) in env_ids.iter().enumerate() {
            frames.rgb(&self.env, i as usize, &mut pixels[k * one..(k + 1) * one]);
        }
        let array = numpy::PyArray1::from_vec(py, pixels);
        array.reshape([env_ids.len(), height as usize, width as usize, 3])
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.env.len()
    }

    /// reset(seeds=None, mask=None, held_out_start=None): seeds (uint64, one per env) reseed
    /// the lanes reset; held_out_start k puts lane i on `cqlarm eval`'s held-out start k + i
    /// of its task, with eval's sensor-noise stream (`cqlarm::env::VecEnv::reset_held_out`).
    #[pyo3(signature = (seeds=None, mask=None, held_out_start=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Option<PyReadonlyArray1<u64>>,
        mask: Option<PyReadonlyArray1<bool>>,
        held_out_start: Option<usize>,
    ) -> PyResult<()> {
        let seeds: Option<Vec<u64>> = seeds.map(|s| s.as_array().to_vec());
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        match (held_out_start, seeds) {
            (Some(_), Some(_)) => Err(value_error("give seeds or a held-out start, not both")),
            (Some(k), None) => self.with_out(py, move |env, out| env.reset_held_out(k, mask.as_deref(), out))?.map_err(env_error),
            (None, seeds) => self.with_out(py, move |env, out| env.reset(seeds.as_deref(), mask.as_deref(), out))?.map_err(env_error),
        }
    }

    /// step(actions): actions an int64 array of shape (num_envs, 2), C-contiguous.
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray2<i64>) -> PyResult<()> {
        let n = self.env.len();
        if actions.shape() != [n, 2] {
            return Err(value_error(format!("actions must have shape ({n}, 2), got {:?}", actions.shape())));
        }
        let actions = actions.as_slice().map_err(|_| value_error("actions must be C-contiguous"))?;
        self.with_out(py, move |env, out| env.step(actions, out))?.map_err(env_error)
    }

    /// set_task(mask=None, task=None, weights=None): the task choice of the lanes in mask (all
    /// without one) from their next reset: a task index (an int, or one per env) or weights.
    #[pyo3(signature = (mask=None, task=None, weights=None))]
    fn set_task(
        &mut self,
        mask: Option<PyReadonlyArray1<bool>>,
        task: Option<PyReadonlyArray1<u8>>,
        weights: Option<Vec<f64>>,
    ) -> PyResult<()> {
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        match (task, weights) {
            (Some(t), None) => {
                let t = t.as_array().to_vec();
                if t.len() != 1 && t.len() != self.env.len() {
                    return Err(value_error(format!("{} tasks for {} envs", t.len(), self.env.len())));
                }
                self.env.set_task(mask.as_deref(), |i| TaskChoice::Fixed(t[if t.len() == 1 { 0 } else { i }])).map_err(env_error)
            }
            (None, Some(w)) => {
                let c = TaskChoice::sampled(&w).map_err(env_error)?;
                self.env.set_task(mask.as_deref(), |_| c.clone()).map_err(env_error)
            }
            _ => Err(value_error("give either task indices or task weights")),
        }
    }

    /// get_state() -> bytes: the full state of every lane (`cqlarm::env::EnvState` as JSON).
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        let json = self.env.state_json().map_err(memory_error)?;
        // new_with: Python's MemoryError where the bytes object cannot be had.
        pyo3::types::PyBytes::new_with(py, json.len(), |bytes| {
            bytes.copy_from_slice(&json);
            Ok(())
        })
    }

    /// set_state(state: bytes): every lane as `get_state` recorded it; a state of another
    /// format, version or number of envs is refused, changing nothing.
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let state: env::EnvState =
            serde_json::from_slice(state).map_err(|e| value_error(format!("set_state: not a state of this environment ({e})")))?;
        self.env.restore(&state).map_err(|e| value_error(format!("set_state: {e}")))
    }

    /// The true (not sensed) state [θ1, θ̇1, θ2, θ̇2] of every lane, a new (num_envs, 4) array.
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let rows: Vec<Vec<f32>> = (0..self.env.len()).map(|i| self.env.state(i).to_vec()).collect();
        PyArray2::from_vec2(py, &rows).expect("rows of 4")
    }

    /// The experiment the environment takes its arm, world, rewards, limits and noise from, as
    /// JSON (the `experiment` of a run's manifest.json).
    #[getter]
    fn experiment_json(&self) -> String {
        serde_json::to_string(self.env.experiment()).expect("serialisable")
    }

    #[getter]
    fn actions(&self) -> Vec<f32> {
        self.env.actions().to_vec()
    }

    /// The persistent output arrays, written in place by every reset and step.
    fn buffers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        d.set_item("obs", self.obs.bind(py))?;
        d.set_item("reward", self.reward.bind(py))?;
        d.set_item("terminated", self.terminated.bind(py))?;
        d.set_item("truncated", self.truncated.bind(py))?;
        for (prefix, info) in [("", &self.info), ("final_", &self.final_info)] {
            d.set_item(format!("{prefix}event"), info.event.bind(py))?;
            d.set_item(format!("{prefix}stage"), info.stage.bind(py))?;
            d.set_item(format!("{prefix}task"), info.task.bind(py))?;
            d.set_item(format!("{prefix}success"), info.success.bind(py))?;
            d.set_item(format!("{prefix}labels"), info.labels.bind(py))?;
        }
        d.set_item("final_obs", self.final_obs.bind(py))?;
        d.set_item("final_mask", self.final_mask.bind(py))?;
        Ok(d)
    }
}

/// The joint actions (n, 2) and the modules (n,) of `Learner.act`.
type Choices<'py> = (Bound<'py, PyArray2<i64>>, Bound<'py, PyArray1<i64>>);

/// A run directory's trained learner as a policy (`cqlarm::agent::Agent`).
#[pyclass(module = "cqlarm._cqlarm", name = "Learner")]
struct Learner {
    agent: cqlarm::agent::Agent,
}

#[pymethods]
impl Learner {
    /// Learner(run_dir, seed=0): the learner at the run's checkpoint, read with `cqlarm eval`'s
    /// validation; `seed` seeds the soft-max draws.
    #[new]
    #[pyo3(signature = (run_dir, seed=0))]
    fn new(py: Python<'_>, run_dir: PathBuf, seed: u64) -> PyResult<Self> {
        let agent = py.detach(|| cqlarm::agent::Agent::load(&run_dir, seed)).map_err(value_error)?;
        Ok(Learner { agent })
    }

    /// act(obs, explore=False) -> (actions (n, 2) int64, modules (n,) int64): obs a
    /// C-contiguous (n, OBS) float32 array of the environment's observation rows.
    #[pyo3(signature = (obs, explore=false))]
    fn act<'py>(&mut self, py: Python<'py>, obs: PyReadonlyArray2<f32>, explore: bool) -> PyResult<Choices<'py>> {
        if obs.shape().len() != 2 || obs.shape()[1] != OBS {
            return Err(value_error(format!("obs must have shape (n, {OBS}), got {:?}", obs.shape())));
        }
        let n = obs.shape()[0];
        let rows = obs.as_slice().map_err(|_| value_error("obs must be C-contiguous"))?;
        let choice = if explore { cqlarm::agent::Choice::SoftMax } else { cqlarm::agent::Choice::Greedy };
        let what = format!("the actions of {n} observation rows");
        let (mut actions, mut modules) = (filled(&what, 2 * n, 0i64).map_err(memory_error)?, filled(&what, n, 0i64).map_err(memory_error)?);
        self.agent.act(rows, choice, &mut actions, &mut modules).map_err(value_error)?;
        Ok((PyArray1::from_vec(py, actions).reshape([n, 2])?, PyArray1::from_vec(py, modules)))
    }

    /// The experiment the learner was trained in, as JSON (a manifest's `experiment`).
    #[getter]
    fn experiment_json(&self) -> String {
        serde_json::to_string(self.agent.experiment()).expect("serialisable")
    }

    /// The tasks the learner was trained on, in its order.
    #[getter]
    fn tasks(&self) -> Vec<String> {
        self.agent.experiment().tasks().into_iter().map(|t| t.name).collect()
    }

    #[getter]
    fn cycles_done(&self) -> u32 {
        self.agent.cycles_done()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.agent.seed()
    }

    #[getter]
    fn beta(&self) -> f32 {
        self.agent.beta()
    }
}

/// simulate(case_json, precision="f64") -> list of JSON lines: `cqlarm simulate`'s output
/// for a case (the same code).
#[pyfunction]
#[pyo3(signature = (case_json, precision="f64"))]
fn simulate(case_json: &str, precision: &str) -> PyResult<Vec<String>> {
    let precision = match precision {
        "f64" => cqlarm::simulate::Precision::F64,
        "f32" => cqlarm::simulate::Precision::F32,
        other => return Err(value_error(format!("precision {other:?}: f64 or f32"))),
    };
    let case = cqlarm::simulate::parse(case_json, "<case>", None).map_err(value_error)?;
    let mut lines = Vec::new();
    cqlarm::simulate::run(&case, precision, |l| lines.push(serde_json::to_string(l).expect("serialisable")));
    Ok(lines)
}

/// A sweep error in Python's words: the fields are the keyword arguments of `cqlarm.sweep`.
fn sweep_error(e: cqlarm::sweep::SweepError) -> PyErr {
    use cqlarm::sweep::SweepError as S;
    match e {
        S::Experiment(e) => experiment_error(e),
        S::Field { field, message } => value_error(format!("{field}={message}")),
        S::Threads(e) => threads_error(e),
        S::Memory(e) => memory_error(e),
        S::Exists(dir) => {
            value_error(format!("{dir} already holds a sweep (manifest.json): continue it with resume=True, or choose another out"))
        }
        other => value_error(other),
    }
}

/// sweep(out, presets, plan, seeds, first_seed, scale, sets, resume, checkpoint_every,
/// progress, threads, shard): runs a sweep as `cqlarm sweep` does (`cqlarm::sweep::watched`),
/// with the GIL released; its defaults are `cqlarm.sweep`'s. `progress(done, total,
/// agent_steps_per_s, learner_cycles_per_s)` is called about five times a second and once at
/// the end (`done` counts a resumed sweep's earlier cycles; the rates are this call's: its
/// agent steps and its learner-cycles over its seconds, as the CLI's bar shows them). Ctrl-C
/// stops it at the end of every learner's current cycle, checkpointed (continue with
/// resume=True).
#[pyfunction]
#[pyo3(signature = (out, presets, plan, seeds, first_seed, scale, sets, resume, checkpoint_every, progress, threads, shard))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    out: PathBuf,
    presets: Vec<String>,
    plan: Option<PathBuf>,
    seeds: u64,
    first_seed: u64,
    scale: &str,
    sets: Vec<String>,
    resume: bool,
    checkpoint_every: u32,
    progress: Option<Py<PyAny>>,
    threads: Option<usize>,
    shard: Option<String>,
) -> PyResult<String> {
    let shard = shard.map(|s| s.parse().map_err(|e| value_error(format!("shard={s}: {e}")))).transpose()?;
    let scale: Scale = scale.parse().map_err(value_error)?;
    let variants = cqlarm::sweep::Request::variants(&presets, plan.as_deref()).map_err(sweep_error)?;
    let overrides = Overrides { sets, ..Default::default() };
    let request = cqlarm::sweep::Request { seeds, first_seed, variants, scale, overrides, shard, checkpoint_every };
    let plan = cqlarm::sweep::Plan::build(&request).map_err(sweep_error)?;
    let stop = AtomicBool::new(false);
    // The first error of a poll (Ctrl-C, or the callback's own): it stops the sweep.
    let mut interrupted: Option<PyErr> = None;
    let finish = py.detach(|| {
        cqlarm::sweep::watched(&plan, &out, resume, cqlarm::engine::eval::Backend::Cpu, threads, &stop, |p| {
            Python::attach(|py| {
                let polled = py.check_signals().and_then(|()| match &progress {
                    Some(cb) => {
                        let rates = (p.agent_steps_per_second(), p.learner_cycles_per_second());
                        cb.call1(py, (p.learner_cycles_done, p.learner_cycles, rates.0, rates.1)).map(drop)
                    }
                    None => Ok(()),
                });
                match polled {
                    Ok(()) => interrupted.is_none(),
                    Err(e) => {
                        interrupted.get_or_insert(e);
                        false
                    }
                }
            })
        })
    });
    let finish = finish.map_err(sweep_error)?;
    let lines = finish.lines(&out);
    match (finish, interrupted) {
        (cqlarm::sweep::Finish::Done { .. }, None) => Ok(lines.join("; ")),
        // A sweep that ended before the stop came is done; the callback's error still stands.
        (cqlarm::sweep::Finish::Done { .. }, Some(e)) => Err(e),
        (cqlarm::sweep::Finish::Stopped { .. }, interrupted) => {
            let why = format!("{}: continue with resume=True", lines.join(" "));
            Err(match interrupted {
                Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => PyKeyboardInterrupt::new_err(why),
                Some(e) => e,
                None => PyRuntimeError::new_err(why),
            })
        }
    }
}

/// report(dirs, out): `cqlarm report` over run and sweep directories, into `out`; returns the
/// files written.
#[pyfunction]
fn report(py: Python<'_>, dirs: Vec<PathBuf>, out: PathBuf) -> PyResult<Vec<PathBuf>> {
    let options = cqlarm::report::Options::default();
    py.detach(|| cqlarm::report::report(&dirs, &out, &options)).map(|r| r.written).map_err(value_error)
}

/// task_index(name) -> int: the task's index in TASKS (the observation's one-hot); any name
/// `cqlarm` reads (T1, C3, T2T1, ...).
#[pyfunction]
fn task_index(name: &str) -> PyResult<u8> {
    let task = cqlarm::tasks::Task::parse(name).map_err(value_error)?;
    Ok(env::task_list().iter().position(|t| t.stages == task.stages).expect("every task of one to three distinct subtasks is listed") as u8)
}

#[pymodule]
fn _cqlarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VecEnv>()?;
    m.add_class::<Learner>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(task_index, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add("OBS", OBS)?;
    m.add("TASKS", env::task_list().into_iter().map(|t| t.name).collect::<Vec<_>>())?;
    m.add("ANGLE_BOUND", env::ANGLE_BOUND)?;
    m.add("SPEED_BOUND", env::SPEED_BOUND)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
