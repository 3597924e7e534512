//! The CQ-L learner (SPEC §4; the paper's §2–§3.2, Eqs. 2 and 4–10): M Q-modules of CMACs,
//! a gating table `s[task][augm][module]` and a bias table `b[task][augm][joint]`.
//!
//! [`Learner::update`] is the whole learning rule of one control step, top to bottom with
//! the paper's equation numbers ([`Learner::prepare`], the normalisation of Eq. 5,
//! [`Learner::apply`]); [`Learner::draw_module`] and [`reference::draw_actions`] are the
//! stochastic switch and the Boltzmann action selector, one arm at a time. The engine takes
//! the draws and softmaxes of up to W arms together, an arm to a vector lane
//! ([`ActionDraws`], [`softmax_lanes`], [`draw_lanes`]), with the same bits; the same code at
//! width 1 serves an arm alone, without a W-lane block.

pub mod config;
pub mod reference;

use rand_core::Rng;
use serde::{Deserialize, Serialize};

pub use config::{Architecture, ConfigError, LearnerConfig, Rules, Selection, MAX_MODULES, MAX_MONOLITHIC_MODULES};

use crate::arm::world::DESTINATIONS;
use crate::cmac::table::JOINTS;
use crate::cmac::{QTable, ACTIONS, TILINGS};
use crate::rng::uniform;
use crate::simd::{F32s, W};
use crate::tasks::{Task, AUGM_STATES};

/// A Q weight beyond this magnitude is divergence: no return in these tasks exceeds a few
/// units (at most 1 per subtask reached; at worst 400 steps of cost 0.025 plus the
/// over-speed penalty, −30), and a CMAC output is the sum of only K = 4 weights.
pub const DIVERGENCE_BOUND: f64 = 100.0;

/// Active CMAC cells of an observation, one per tiling.
pub type Cells = [u32; TILINGS];

/// Which training phase a step belongs to (SPEC §4, the paper's §6.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Elemental tasks only; Q, gating and bias updated every step (composite rules aside).
    One,
    /// All tasks; Q-modules frozen, gating and bias updated only when augm changes.
    Two,
}

/// One control step of one arm, as the learner sees it.
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    /// The task's index in the learner's task list.
    pub task: usize,
    /// Composite tasks have a learnt bias; elemental ones a bias fixed at 0.
    pub composite: bool,
    /// Bits before (u) and after (u') the step.
    pub augm: u8,
    pub next_augm: u8,
    /// sel(t), the module that chose the actions.
    pub module: usize,
    /// a_j, the action index of each joint.
    pub actions: [usize; JOINTS],
    /// Active cells of the observation x.
    pub x: &'a Cells,
    /// The payoff R.
    pub reward: f32,
    /// A collision or the final arrival: the target does not bootstrap.
    pub terminated: bool,
    /// Active cells of the next observation y.
    pub y: &'a Cells,
    /// sel(t+1), drawn from g(τ, u') when the step does not terminate.
    pub next_module: Option<usize>,
    /// The step's events for every module's payoff (`reward-machine`; `None` otherwise).
    pub counterfactual: Option<Counterfactual>,
}

/// What a step means to each module of a reward machine (CRM's counterfactual experience):
/// module k's payoff is `entry` and its episode ends where the hand entered D_k (bit k of
/// `labels`), `moving` and it goes on where it did not; a collision ends every module's,
/// with the step's payoff R.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counterfactual {
    pub collided: bool,
    /// The destinations entered in the step (bit k for D_k).
    pub labels: u8,
    /// The payoff of an arrival at the first entry's joint speed: R itself for the current
    /// subtask's destination.
    pub entry: f32,
    /// The payoff of the step without an arrival.
    pub moving: f32,
}

impl Counterfactual {
    /// Module k's payoff and whether its episode ends, given the step's payoff R.
    #[inline(always)]
    pub fn of(&self, k: usize, reward: f32) -> (f32, bool) {
        if self.collided {
            (reward, true)
        } else if self.labels >> k & 1 != 0 {
            (self.entry, true)
        } else {
            (self.moving, false)
        }
    }
}

/// What [`Learner::prepare`] computes of a step's update, for [`Learner::apply`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prepared {
    /// D, K(t) and q_des = D − K(t), per joint.
    pub target: [f32; JOINTS],
    pub k: [f32; JOINTS],
    pub q_des: [f32; JOINTS],
    /// q_{i,j}(x, a_j).
    pub q_i: [[f32; JOINTS]; MAX_MODULES],
    /// The gating outputs s_i and the unnormalised log posterior, per module (−∞ after M).
    pub s: [f32; MAX_MODULES],
    pub log_h: [f32; MAX_MODULES],
}

/// What an update computed (returned for tests and diagnostics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    /// D, the desired output of the architecture, per joint.
    pub target: [f32; JOINTS],
    /// q_des = D − K(t).
    pub q_des: [f32; JOINTS],
    /// g_i, the gating prior, and h_i, the posterior (Eq. 5), per module.
    pub prior: [f32; MAX_MODULES],
    pub posterior: [f32; MAX_MODULES],
    /// Which parts were updated under the paper's rules.
    pub updated_q: bool,
    pub updated_gating: bool,
    pub updated_bias: bool,
}

/// The parts of the architecture that learn from a step ([`Learner::learning`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Learning {
    pub q: bool,
    pub gating: bool,
    pub bias: bool,
}

impl Learning {
    /// Whether any part learns: when none does, [`Learner::update`] would change nothing.
    pub fn any(self) -> bool {
        self.q || self.gating || self.bias
    }
}

/// A CQ-L learner: Q-modules, gating and bias (or, `monolithic`, a Q-module per row).
#[derive(Clone, Debug, PartialEq)]
pub struct Learner {
    pub config: LearnerConfig,
    pub q: QTable,
    /// `s[task][augm][module]`, flattened (empty for `monolithic`).
    pub gating: Vec<f32>,
    /// `b[task][augm]` per joint, flattened (empty for `monolithic`).
    pub bias: Vec<[f32; JOINTS]>,
    tasks: usize,
    /// `monolithic` and `reward-machine`: the module of each (task, augm) row. A row no
    /// trial acts in (a finished composite's bits, or bits its task cannot reach) has the
    /// task's last stage's module, so that every observation gets an action, as every row
    /// of CQ-L's gating does.
    rows: Vec<u16>,
}

/// The Q-modules a learner of `config` has for `tasks`: M for `cql`; one per (task, stage
/// augm) for `monolithic`, numbered in task order; one per destination for
/// `reward-machine`, numbered by destination.
pub fn module_count(config: &LearnerConfig, tasks: &[Task]) -> usize {
    match config.architecture {
        Architecture::Cql => config.modules,
        Architecture::Monolithic => tasks.iter().map(|t| t.stages.len()).sum(),
        Architecture::RewardMachine => DESTINATIONS,
    }
}

impl Learner {
    /// Random Q weights in (−init_weight, init_weight), s = 0, b = 0, for `tasks`.
    pub fn new<R: Rng>(config: LearnerConfig, tasks: &[Task], rng: &mut R) -> Self {
        let q = QTable::random(module_count(&config, tasks), config.init_weight as f64, rng);
        Self::with_table(config, tasks, q)
    }

    /// A learner with the given Q table, s = 0, b = 0.
    pub fn with_table(config: LearnerConfig, tasks: &[Task], q: QTable) -> Self {
        let m = module_count(&config, tasks);
        assert_eq!(q.modules(), m);
        let n = tasks.len();
        match config.architecture {
            Architecture::Cql => Self {
                config,
                q,
                gating: vec![0.0; n * AUGM_STATES * m],
                bias: vec![[0.0; JOINTS]; n * AUGM_STATES],
                tasks: n,
                rows: Vec::new(),
            },
            Architecture::Monolithic | Architecture::RewardMachine => {
                let mut rows = vec![0u16; n * AUGM_STATES];
                let mut next = 0u16;
                for (ti, t) in tasks.iter().enumerate() {
                    let augms = t.stage_augms();
                    // Monolithic: a module per (task, stage), numbered in order; the reward
                    // machine: the stage's destination's.
                    let modules: Vec<u16> = t
                        .stages
                        .iter()
                        .enumerate()
                        .map(|(k, &dest)| match config.architecture {
                            Architecture::Monolithic => next + k as u16,
                            _ => dest as u16,
                        })
                        .collect();
                    next += t.stages.len() as u16;
                    // A stage's row has its module; a row no trial acts in, the last stage's.
                    let last = *modules.last().expect("a task has a stage");
                    for (v, row) in rows[ti * AUGM_STATES..(ti + 1) * AUGM_STATES].iter_mut().enumerate() {
                        *row = augms.iter().position(|&u| u as usize == v).map_or(last, |k| modules[k]);
                    }
                }
                Self { config, q, gating: Vec::new(), bias: Vec::new(), tasks: n, rows }
            }
        }
    }

    pub fn tasks(&self) -> usize {
        self.tasks
    }

    pub fn monolithic(&self) -> bool {
        self.config.architecture == Architecture::Monolithic
    }

    /// Whether a gating module chooses the module in control ([`Architecture::gated`]);
    /// without one, the row's own module is (no draw), and there is no bias.
    #[inline(always)]
    pub fn gated(&self) -> bool {
        self.config.architecture.gated()
    }

    #[inline(always)]
    fn row(&self, task: usize, augm: u8) -> usize {
        debug_assert!(task < self.tasks && (augm as usize) < AUGM_STATES);
        task * AUGM_STATES + augm as usize
    }

    /// Without a gating: the module of row (task, augm).
    #[inline(always)]
    fn row_module(&self, task: usize, augm: u8) -> usize {
        self.rows[self.row(task, augm)] as usize
    }

    /// The gating outputs `s[task][augm][·]` (empty without a gating).
    #[inline(always)]
    pub fn gating_outputs(&self, task: usize, augm: u8) -> &[f32] {
        if !self.gated() {
            return &[];
        }
        let m = self.config.modules;
        let r = self.row(task, augm) * m;
        &self.gating[r..r + m]
    }

    fn gating_outputs_mut(&mut self, task: usize, augm: u8) -> &mut [f32] {
        let m = self.config.modules;
        let r = self.row(task, augm) * m;
        &mut self.gating[r..r + m]
    }

    /// g = `softmax(s[task][augm])`, the prior of the stochastic switch.
    #[inline(always)]
    pub fn prior(&self, task: usize, augm: u8) -> [f32; MAX_MODULES] {
        softmax(self.gating_outputs(task, augm), 1.0)
    }

    /// b(task, augm) (0 without a gating).
    #[inline(always)]
    pub fn bias(&self, task: usize, augm: u8) -> [f32; JOINTS] {
        if !self.gated() {
            return [0.0; JOINTS];
        }
        self.bias[self.row(task, augm)]
    }

    /// sel drawn from g(task, augm); without a gating, the row's own module (no draw).
    #[inline(always)]
    pub fn draw_module<R: Rng>(&self, task: usize, augm: u8, rng: &mut R) -> usize {
        if !self.gated() {
            return self.row_module(task, augm);
        }
        draw(&self.prior(task, augm)[..self.config.modules], rng)
    }

    /// sel(t+1) after a step from bits `augm` under `module` to bits `next_augm`: `module`
    /// itself where the selection rule holds it through the stage (no draw), otherwise
    /// [`Learner::draw_module`] from g(task, next_augm).
    #[inline(always)]
    pub fn next_module<R: Rng>(&self, task: usize, augm: u8, module: usize, next_augm: u8, rng: &mut R) -> usize {
        if self.config.selection.holds(augm, next_augm) {
            return module;
        }
        self.draw_module(task, next_augm, rng)
    }

    /// The module with the largest gating output (the first on a tie); without a gating,
    /// the row's own module.
    #[inline(always)]
    pub fn greedy_module(&self, task: usize, augm: u8) -> usize {
        if !self.gated() {
            return self.row_module(task, augm);
        }
        argmax(self.gating_outputs(task, augm))
    }

    /// [`reference::draw_actions`] deferred: the Q-values it reads and the uniforms it draws
    /// (from `rng`, now, in the same order) go into a free slot of `draws`, whose
    /// [`ActionDraws::draw`] then gives the same actions.
    #[inline(always)]
    pub fn push_actions<const N: usize, R: Rng>(&self, draws: &mut ActionDraws<N>, module: usize, x: &Cells, beta: f32, rng: &mut R) {
        let q = [self.q.q_lanes(module, 0, x), self.q.q_lanes(module, 1, x)];
        let u = [uniform(rng) as f32, uniform(rng) as f32];
        draws.push(q, beta, u);
    }

    /// Which parts learn from a step of a composite or elemental task that changes augm or
    /// keeps it (SPEC §4 step 6: the paper's §3.2 and §6.3, each a switch of `Rules`). In a
    /// composite task the Q-modules learn only in steps that keep augm and the bias only in
    /// steps that change it; an elemental task's arrival is an ordinary terminal Q update.
    /// Phase 2 freezes Q and lets gating and bias learn only when augm changes, so that under
    /// the paper's rules a phase-2 step between arrivals learns nothing. `monolithic`: Q
    /// learns at every step; `reward-machine`: at every step but where phase 2 freezes Q.
    #[inline(always)]
    pub fn learning(&self, composite: bool, changed: bool, phase: Phase) -> Learning {
        match self.config.architecture {
            Architecture::Cql => {}
            Architecture::Monolithic => return Learning { q: true, gating: false, bias: false },
            Architecture::RewardMachine => {
                let q = !(phase == Phase::Two && self.config.rules.phase2_freezes_q);
                return Learning { q, gating: false, bias: false };
            }
        }
        let rules = &self.config.rules;
        let q = !(rules.q_skips_arrivals && composite && changed);
        let bias = composite && (changed || !rules.bias_only_at_arrivals);
        match phase {
            Phase::One => Learning { q, gating: true, bias },
            Phase::Two => {
                let gate = changed || !rules.phase2_arrivals_only;
                Learning { q: q && !rules.phase2_freezes_q, gating: gate, bias: bias && gate }
            }
        }
    }

    /// The learning rule of one control step (SPEC §4 steps 4–6), under the paper's rules on
    /// which parts learn when: [`Learner::prepare`], the prior and posterior normalised
    /// (Eq. 5), [`Learner::apply`]. (The engine runs these pieces for 8 arms at a time, the
    /// normalisations lane-wise; this is the one-arm form.)
    #[inline(always)]
    pub fn update(&mut self, t: &Transition<'_>, phase: Phase) -> Update {
        match self.config.architecture {
            Architecture::Cql => {}
            Architecture::Monolithic => return self.update_monolithic(t),
            Architecture::RewardMachine => return self.update_reward_machine(t),
        }
        let m = self.config.modules;
        let p = self.prepare(t);
        let [prior, posterior] = softmax_each::<2, MAX_MODULES>([&p.s[..m], &p.log_h[..m]], 1.0);
        self.apply(t, &p, &prior, &posterior, phase)
    }

    /// The update's steps 4 and 5 up to the normalisation: the target, q_des, each module's
    /// prediction and its unnormalised log posterior (a CQ-L learner; reads only).
    #[inline(always)]
    pub fn prepare(&self, t: &Transition<'_>) -> Prepared {
        let m = self.config.modules;
        let sigma2 = self.config.sigma * self.config.sigma;

        // Step 4: the target D = R + max_l q_{sel(t+1)}(y, l) + b(τ, u'), or R when terminal.
        let mut target = [t.reward; JOINTS];
        if !t.terminated {
            let next = t.next_module.expect("a non-terminal step draws sel(t+1)");
            let b_next = if t.composite { self.bias(t.task, t.next_augm) } else { [0.0; JOINTS] };
            for j in 0..JOINTS {
                target[j] += self.q.max_q(next, j, t.y) + b_next[j];
            }
        }
        // K(t) = b(τ, u); Q̂(t) = q_sel(x, a) + K(t); q_des = D − K(t).
        let k = if t.composite { self.bias(t.task, t.augm) } else { [0.0; JOINTS] };
        let mut q_des = [0.0f32; JOINTS];
        for j in 0..JOINTS {
            q_des[j] = target[j] - k[j];
        }

        // Step 5: each module's prediction q_i = [q_{i,1}(x, a_1), q_{i,2}(x, a_2)], its
        // Gaussian likelihood (Eq. 4) and the posterior h_i = g_i p_i / Σ g_j p_j (Eq. 5),
        // in log space: log h_i = s_i − ‖q_des − q_i‖² / 2σ² − logsumexp(·); the prior g
        // is softmax(s).
        let mut q_i = [[0.0f32; JOINTS]; MAX_MODULES];
        let mut log_h = [f32::NEG_INFINITY; MAX_MODULES];
        let mut s = [f32::NEG_INFINITY; MAX_MODULES];
        s[..m].copy_from_slice(self.gating_outputs(t.task, t.augm));
        for i in 0..m {
            let mut dist2 = 0.0f32;
            for j in 0..JOINTS {
                q_i[i][j] = self.q.q(i, j, t.x, t.actions[j]);
                dist2 += (q_des[j] - q_i[i][j]).powi(2);
            }
            log_h[i] = s[i] - dist2 / (2.0 * sigma2);
        }
        Prepared { target, k, q_des, q_i, s, log_h }
    }

    /// The update's step 6 given the prior g = softmax(s) and the posterior h =
    /// softmax(log h) of `p` (their first M entries): which parts learn, and their steps.
    #[inline(always)]
    pub fn apply(
        &mut self,
        t: &Transition<'_>,
        p: &Prepared,
        prior: &[f32; MAX_MODULES],
        posterior: &[f32; MAX_MODULES],
        phase: Phase,
    ) -> Update {
        let m = self.config.modules;
        let sigma2 = self.config.sigma * self.config.sigma;
        let Prepared { target, k, q_des, q_i, .. } = *p;
        let Learning { q: updated_q, gating: updated_gating, bias: updated_bias } =
            self.learning(t.composite, t.next_augm != t.augm, phase);

        if updated_q {
            // Eqs. 6 and 8: q_{i,j}(x, a_j) += α_Q (1/σ²) h_i (q_des,j − q_{i,j}(x, a_j)).
            let rate = self.config.alpha_q / sigma2;
            for i in 0..m {
                for j in 0..JOINTS {
                    let step = rate * posterior[i];
                    self.q.learn(i, j, t.x, t.actions[j], step, q_des[j] - q_i[i][j]);
                }
            }
        }
        if updated_gating {
            // Eqs. 7 and 9: s_i += α_g (h_i − g_i).
            let rate = self.config.gating_rate;
            for (i, s) in self.gating_outputs_mut(t.task, t.augm).iter_mut().enumerate() {
                *s += rate * (posterior[i] - prior[i]);
            }
        }
        if updated_bias {
            // Eq. 10: b(τ, u) += α_b (D − Q̂(t)), Q̂(t) = q_sel(x, a) + b(τ, u).
            let rate = self.config.bias_rate;
            let row = self.row(t.task, t.augm);
            for j in 0..JOINTS {
                let predicted = q_i[t.module][j] + k[j];
                self.bias[row][j] += rate * (target[j] - predicted);
            }
        }
        Update { target, q_des, prior: *prior, posterior: *posterior, updated_q, updated_gating, updated_bias }
    }

    /// Singh's one-for-one architecture: one-step Q-learning of the row's own module over the
    /// augmented state, D = R + max_l q_{(τ,u')}(y, l) (R when terminal), at every step, with
    /// the step α_Q/σ² that CQ-L gives a module of posterior 1.
    #[inline(always)]
    fn update_monolithic(&mut self, t: &Transition<'_>) -> Update {
        let target =
            self.q_learning(t.module, t.reward, (!t.terminated).then(|| t.next_module.expect("a non-terminal step draws sel(t+1)")), t);
        own_update(t.module, target)
    }

    /// One-step Q-learning of `module` on the step at the step α_Q/σ² that CQ-L gives a
    /// module of posterior 1: D = `reward` + max_l q_{bootstrap}(y, l), or `reward` alone
    /// without a module to bootstrap on (the episode ends). Returns D.
    #[inline(always)]
    fn q_learning(&mut self, module: usize, reward: f32, bootstrap: Option<usize>, t: &Transition<'_>) -> [f32; JOINTS] {
        let rate = self.config.alpha_q / (self.config.sigma * self.config.sigma);
        let mut target = [reward; JOINTS];
        if let Some(next) = bootstrap {
            for (j, d) in target.iter_mut().enumerate() {
                *d += self.q.max_q(next, j, t.y);
            }
        }
        for (j, d) in target.iter().enumerate() {
            let q = self.q.q(module, j, t.x, t.actions[j]);
            self.q.learn(module, j, t.x, t.actions[j], rate, d - q);
        }
        target
    }
}

/// What a one-module update reports: its target, and the module in control at posterior 1.
#[inline(always)]
fn own_update(module: usize, target: [f32; JOINTS]) -> Update {
    let mut one = [0.0; MAX_MODULES];
    if module < MAX_MODULES {
        one[module] = 1.0;
    }
    Update { target, q_des: target, prior: one, posterior: one, updated_q: true, updated_gating: false, updated_bias: false }
}

impl Learner {
    /// A reward machine's counterfactual update (CRM): every module k by one-step
    /// Q-learning on the step with its own payoff and termination ([`Counterfactual::of`]),
    /// D = R_k + max_l q_k(y, l) (R_k when its episode ends), at the step α_Q/σ². The
    /// update reported is the module in control's.
    #[inline(always)]
    fn update_reward_machine(&mut self, t: &Transition<'_>) -> Update {
        let cf = t.counterfactual.expect("a reward machine's step carries its events");
        let mut own = [0.0; JOINTS];
        for k in 0..self.q.modules() {
            let (reward, ends) = cf.of(k, t.reward);
            let target = self.q_learning(k, reward, (!ends).then_some(k), t);
            if k == t.module {
                own = target;
            }
        }
        own_update(t.module, own)
    }
}

/// softmax(β v) in the first v.len() entries of an N-array (the rest are 0), β > 0, at
/// most 16 values: one row of [`softmax_each`].
#[inline(always)]
pub fn softmax<const N: usize>(v: &[f32], beta: f32) -> [f32; N] {
    let [p] = softmax_each::<1, N>([v], beta);
    p
}

/// softmax(β v) of each of R rows of at most N ≤ 16 values, side by side, each in the first
/// v.len() entries of an N-array (the rest are 0), β > 0: the exponentials
/// ([`F32s::exp`], bit-identical to the scalar `exp`) in vectors of 8 lanes (one when
/// N ≤ 8, two otherwise), the sum in index order, each entry divided by it. The learner's
/// three uses: the prior (one row of ≤ 8 modules), the prior and the posterior of an
/// update (two rows), both joints' action distributions (two rows of 11).
#[inline(always)]
pub fn softmax_each<const R: usize, const N: usize>(v: [&[f32]; R], beta: f32) -> [[f32; N]; R] {
    const { assert!(N <= 2 * W) };
    if N <= W {
        softmax_blocks::<R, 1, N>(v, beta)
    } else {
        softmax_blocks::<R, 2, N>(v, beta)
    }
}

/// [`softmax_each`] over B blocks of 8 lanes a row (B W ≥ N): each row loaded block by block
/// with −∞ padding, [`softmax_rows`], and the used entries read back (the rest 0). Plain
/// loops, not `array::map`: a closure handed to a std function is compiled apart from the
/// engine's instruction-set dispatch.
#[inline(always)]
fn softmax_blocks<const R: usize, const B: usize, const N: usize>(v: [&[f32]; R], beta: f32) -> [[f32; N]; R] {
    let mut z = [[F32s::splat(0.0); B]; R];
    for (z, v) in z.iter_mut().zip(&v) {
        debug_assert!(v.len() <= N);
        for (b, z) in z.iter_mut().enumerate() {
            *z = F32s::load_padded(v.get(b * W..).unwrap_or(&[]), f32::NEG_INFINITY);
        }
    }
    let p = softmax_rows(z, beta);
    let mut out = [[0.0f32; N]; R];
    for ((o, v), p) in out.iter_mut().zip(&v).zip(&p) {
        for (i, o) in o.iter_mut().enumerate() {
            *o = if i < v.len() { p[i / W].0[i % W] } else { 0.0 };
        }
    }
    out
}

/// softmax(β z) of each row of `z` over its lanes in order, its unused lanes −∞ (β > 0):
/// lane i is exp(β (z_i − max)) / Σ, the sum in index order — the same bits as a scalar
/// loop over the used lanes (an unused lane's exponential is +0, and adding +0 changes no
/// bit). These chains of dependent operations are what a control step waits on, so the
/// maximum is a tree, not a fold, the division one vector operation, and the rows go
/// through each stage together so that their chains overlap. The blocks are of 8 lanes, one
/// AVX register, and the −∞ lanes are carried through to the sum: given lanes it can see
/// unused, or a vector of 16, LLVM takes the exponentials one lane at a time.
#[inline(always)]
fn softmax_rows<const R: usize, const B: usize>(z: [[F32s<W>; B]; R], beta: f32) -> [[F32s<W>; B]; R] {
    let mut max = [f32::NEG_INFINITY; R];
    for (m, row) in max.iter_mut().zip(&z) {
        for b in row {
            *m = m.max(b.max_lane());
        }
    }
    let mut e = z;
    for (row, &m) in e.iter_mut().zip(&max) {
        for b in row {
            *b = (F32s::splat(beta) * (*b - F32s::splat(m))).exp();
        }
    }
    let mut sum = [0.0f32; R];
    for (s, row) in sum.iter_mut().zip(&e) {
        for b in row {
            for &x in &b.0 {
                *s += x;
            }
        }
    }
    for (row, &s) in e.iter_mut().zip(&sum) {
        for b in row {
            *b = *b / F32s::splat(s);
        }
    }
    e
}

/// The Boltzmann action draws (Eq. 2) of up to W arms taken together, an arm to a lane: the
/// arms' Q-values are transposed as they come in, so that action a of every arm is one
/// vector, and the maximum, the exponentials, the sum in action order, the division and the
/// draw's partial sums are each one lane-wise operation for all of them.
///
/// Each lane does the operations of [`reference::draw_actions`] in the same order, so gives its
/// index bit for bit (the maximum is exact in any order; it ignores NaN, as `f32::max`
/// does). One arm at a time, those operations are one chain of dependent steps that the
/// control step waits on; here the chains of W arms run side by side.
/// `N` is the lane width: W for a block of arms, 1 for an arm alone (the same operations).
#[derive(Clone, Debug)]
pub struct ActionDraws<const N: usize = W> {
    /// q[j][a], lane s: arm s's q_{module, j}(x, a).
    q: [[F32s<N>; ACTIONS]; JOINTS],
    beta: F32s<N>,
    /// The uniform of each joint's draw.
    u: [F32s<N>; JOINTS],
    len: usize,
}

impl<const N: usize> Default for ActionDraws<N> {
    fn default() -> Self {
        Self { q: [[F32s::splat(0.0); ACTIONS]; JOINTS], beta: F32s::splat(1.0), u: [F32s::splat(0.0); JOINTS], len: 0 }
    }
}

impl<const N: usize> ActionDraws<N> {
    /// Arms pushed since the last draw.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether every lane holds an arm (the next push needs a draw first).
    pub fn is_full(&self) -> bool {
        self.len == N
    }

    /// Adds an arm: the 16 sums of [`QTable::q_lanes`] of each joint (11 Q-values, then
    /// padding), β, and the uniform in [0, 1) of each joint's draw.
    #[inline(always)]
    pub fn push(&mut self, q: [F32s<{ crate::cmac::table::STRIDE }>; JOINTS], beta: f32, u: [f32; JOINTS]) {
        assert!(self.len < N, "a full batch of action draws is drawn before the next push");
        let s = self.len;
        for j in 0..JOINTS {
            for a in 0..ACTIONS {
                self.q[j][a].0[s] = q[j].0[a];
            }
            self.u[j].0[s] = u[j];
        }
        self.beta.0[s] = beta;
        self.len += 1;
    }

    /// The actions of the arms pushed, in the order pushed (the entries after `len` are
    /// of lanes left over from earlier draws, computed and meaningless); empties the batch.
    #[inline(always)]
    pub fn draw(&mut self) -> [[usize; JOINTS]; N] {
        let mut out = [[0; JOINTS]; N];
        for j in 0..JOINTS {
            let mut p = self.q[j];
            softmax_lanes(&mut p, self.beta);
            for (out, a) in out.iter_mut().zip(draw_lanes(&p, self.u[j])) {
                out[j] = a;
            }
        }
        self.len = 0;
        out
    }
}

/// softmax(β z) over the entries of `z`, lane by lane (each lane one row, `z[i]` its entry i),
/// in place: in each lane exactly the operations of [`softmax`] in the same order (the
/// maximum as a fold that ignores NaN, which gives `f32::max`'s value; the sum in index
/// order), so the same bits, for N rows at once.
#[inline(always)]
pub fn softmax_lanes<const N: usize>(z: &mut [F32s<N>], beta: F32s<N>) {
    let mut m = F32s::splat(f32::NEG_INFINITY);
    for z in z.iter() {
        m = z.max(m);
    }
    let mut sum = F32s::splat(0.0);
    for z in z.iter_mut() {
        *z = (beta * (*z - m)).exp();
        sum = sum + *z;
    }
    for z in z.iter_mut() {
        *z = *z / sum;
    }
}

/// [`draw`] lane by lane: lane s's index drawn with probabilities p[·] lane s at uniform u
/// lane s, the same index as `draw` gives.
#[inline(always)]
pub fn draw_lanes<const N: usize>(p: &[F32s<N>], u: F32s<N>) -> [usize; N] {
    // The first index whose partial sum exceeds u (∞: none).
    let mut acc = F32s::splat(0.0);
    let mut first = F32s::splat(f32::INFINITY);
    for (i, &p) in p.iter().enumerate() {
        acc = acc + p;
        first = first.min(F32s::select(u.lt(acc), F32s::splat(i as f32), F32s::splat(f32::INFINITY)));
    }
    let mut out = [0; N];
    for (s, out) in out.iter_mut().enumerate() {
        *out = if first.0[s] < p.len() as f32 {
            first.0[s] as usize
        } else {
            // Rounding left u above the last partial sum: the last index with mass.
            (0..p.len()).rev().find(|&i| p[i].0[s] > 0.0).unwrap_or(0)
        };
    }
    out
}

/// An index drawn with probabilities `p` (summing to 1): the first i with u < p_0 + … + p_i
/// for u uniform in [0, 1), kept with a conditional move rather than found with a branch
/// per index, whose mispredictions stall the steps after it.
#[inline(always)]
pub fn draw<R: Rng>(p: &[f32], rng: &mut R) -> usize {
    let u = uniform(rng) as f32;
    let mut acc = 0.0;
    let mut first = usize::MAX;
    for (i, &pi) in p.iter().enumerate() {
        acc += pi;
        first = first.min(if u < acc { i } else { usize::MAX });
    }
    if first < p.len() {
        return first;
    }
    // Rounding left u above the last partial sum: the last index with mass.
    p.iter().rposition(|&pi| pi > 0.0).unwrap_or(0)
}

/// The first index of the largest value.
#[inline(always)]
pub fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}
