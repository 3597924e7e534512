//! The batched f32 kernel: B arms stepped in lockstep through one control period, in
//! structure-of-arrays form (SPEC §5), with collision and arrival detection after every
//! RK4 substep (SPEC §1.4). The scalar f64 twin is `reference.rs`.
//!
//! Arms are processed in chunks of 8 or 16 lanes ([`Choice`]). The kernel is written once over
//! [`Lanes`]: the portable lane arrays, which LLVM vectorises, and at 16 lanes under AVX-512
//! explicit registers (`simd::zmm::Zmm`), which keep a chunk's whole RK4 chain in registers (the
//! chain's latency, not its arithmetic, sets a chunk's time, so 16 lanes in one register
//! cost about what 8 do). Every lane of a chunk runs the same
//! instructions for all T_c/h substeps; a lane whose event has happened is masked (its
//! state frozen at the event's substep), and a chunk stops early once all its lanes are
//! done. A lane's result depends only on its own inputs: it is bit-identical whatever its
//! position, the batch size, the thread count and the instruction set.
//!
//! Trigonometry is the bulk of the work, so each evaluation point gets one `sincos` per
//! joint (sin(θ1+θ2) and cos(θ1+θ2) follow from the sum formulas), and the values at the
//! end of a substep serve both its collision check and the first RK4 stage of the next.

use crate::memory::{filled, OutOfMemory};
use crate::simd::multiversion;

#[cfg(target_arch = "x86_64")]
use crate::simd::zmm::{Avx512, Zmm};
use crate::simd::{sincos, Choice, F32s, Isa, LaneMask, Lanes, W, W16};
use std::ops::BitOr;

use super::world::Circle;
use super::{code, ArmParams, World};

/// The batch: one array per per-arm quantity, all of the same length B.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArmBatch {
    /// θ1 (rad), in and out.
    pub th1: Vec<f32>,
    /// θ̇1 (rad/s), in and out.
    pub thd1: Vec<f32>,
    /// θ2 (rad), in and out.
    pub th2: Vec<f32>,
    /// θ̇2 (rad/s), in and out.
    pub thd2: Vec<f32>,
    /// Position-change command Δθ1 of this period (rad), in.
    pub cmd1: Vec<f32>,
    /// Position-change command Δθ2 of this period (rad), in.
    pub cmd2: Vec<f32>,
    /// Destinations whose arrival ends the period, bit k for destination k, in.
    pub arrival_mask: Vec<u8>,
    /// Destinations whose entry is only recorded (in `labels`), bit k for destination k, in.
    pub label_mask: Vec<u8>,
    /// Event code of the period ([`super::code`]; [`super::Event::from_code`]), out.
    pub event: Vec<u8>,
    /// Substep at which the event happened (1 ..= T_c/h), or 0 without an event, out.
    pub substep: Vec<u8>,
    /// The destinations of `arrival_mask | label_mask` that the hand was within the
    /// tolerance of at some substep of the period (the one that ended it included), out.
    pub labels: Vec<u8>,
    /// |θ̇1| + |θ̇2| at the first substep that set a label (0 without one), out.
    pub label_speed: Vec<f32>,
}

impl ArmBatch {
    /// B arms, all at rest at θ = 0 with zero commands and no arrival checks.
    pub fn new(len: usize) -> Self {
        Self::try_new(len).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The bytes a lane takes: seven f32 and five u8 columns.
    pub const BYTES_PER_LANE: usize = 7 * 4 + 5;

    /// [`ArmBatch::new`], or the error naming the memory it could not have.
    pub fn try_new(len: usize) -> Result<Self, OutOfMemory> {
        let what = format!("an arm batch of {len} lanes");
        let zeros = || filled(&what, len, 0.0f32);
        let codes = || filled(&what, len, 0u8);
        Ok(Self {
            th1: zeros()?,
            thd1: zeros()?,
            th2: zeros()?,
            thd2: zeros()?,
            cmd1: zeros()?,
            cmd2: zeros()?,
            arrival_mask: codes()?,
            label_mask: codes()?,
            event: codes()?,
            substep: codes()?,
            labels: codes()?,
            label_speed: zeros()?,
        })
    }

    pub fn len(&self) -> usize {
        self.th1.len()
    }

    pub fn is_empty(&self) -> bool {
        self.th1.is_empty()
    }

    /// State [θ1, θ̇1, θ2, θ̇2] of arm i.
    pub fn state(&self, i: usize) -> [f32; 4] {
        [self.th1[i], self.thd1[i], self.th2[i], self.thd2[i]]
    }

    pub fn set_state(&mut self, i: usize, z: [f32; 4]) {
        [self.th1[i], self.thd1[i], self.th2[i], self.thd2[i]] = z;
    }

    fn view(&mut self) -> View<'_> {
        assert!(
            [self.thd1.len(), self.th2.len(), self.thd2.len(), self.cmd1.len(), self.cmd2.len()]
                .iter()
                .chain(&[
                    self.arrival_mask.len(),
                    self.label_mask.len(),
                    self.event.len(),
                    self.substep.len(),
                    self.labels.len(),
                    self.label_speed.len(),
                ])
                .all(|&n| n == self.th1.len()),
            "ArmBatch arrays must all have the same length"
        );
        View {
            th1: &mut self.th1,
            thd1: &mut self.thd1,
            th2: &mut self.th2,
            thd2: &mut self.thd2,
            cmd1: &self.cmd1,
            cmd2: &self.cmd2,
            arrival_mask: &self.arrival_mask,
            label_mask: &self.label_mask,
            event: &mut self.event,
            substep: &mut self.substep,
            labels: &mut self.labels,
            label_speed: &mut self.label_speed,
        }
    }
}

/// A contiguous range of a batch's arms, split for threads.
struct View<'a> {
    th1: &'a mut [f32],
    thd1: &'a mut [f32],
    th2: &'a mut [f32],
    thd2: &'a mut [f32],
    cmd1: &'a [f32],
    cmd2: &'a [f32],
    arrival_mask: &'a [u8],
    label_mask: &'a [u8],
    event: &'a mut [u8],
    substep: &'a mut [u8],
    labels: &'a mut [u8],
    label_speed: &'a mut [f32],
}

impl<'a> View<'a> {
    fn len(&self) -> usize {
        self.th1.len()
    }

    /// Lane `i` alone.
    fn lane(&mut self, i: usize) -> View<'_> {
        let r = i..i + 1;
        View {
            th1: &mut self.th1[r.clone()],
            thd1: &mut self.thd1[r.clone()],
            th2: &mut self.th2[r.clone()],
            thd2: &mut self.thd2[r.clone()],
            cmd1: &self.cmd1[r.clone()],
            cmd2: &self.cmd2[r.clone()],
            arrival_mask: &self.arrival_mask[r.clone()],
            label_mask: &self.label_mask[r.clone()],
            event: &mut self.event[r.clone()],
            substep: &mut self.substep[r.clone()],
            labels: &mut self.labels[r.clone()],
            label_speed: &mut self.label_speed[r],
        }
    }

    fn split_at(self, mid: usize) -> (View<'a>, View<'a>) {
        let (th1a, th1b) = self.th1.split_at_mut(mid);
        let (thd1a, thd1b) = self.thd1.split_at_mut(mid);
        let (th2a, th2b) = self.th2.split_at_mut(mid);
        let (thd2a, thd2b) = self.thd2.split_at_mut(mid);
        let (cmd1a, cmd1b) = self.cmd1.split_at(mid);
        let (cmd2a, cmd2b) = self.cmd2.split_at(mid);
        let (maska, maskb) = self.arrival_mask.split_at(mid);
        let (laba, labb) = self.label_mask.split_at(mid);
        let (eva, evb) = self.event.split_at_mut(mid);
        let (suba, subb) = self.substep.split_at_mut(mid);
        let (labelsa, labelsb) = self.labels.split_at_mut(mid);
        let (speeda, speedb) = self.label_speed.split_at_mut(mid);
        (
            View {
                th1: th1a,
                thd1: thd1a,
                th2: th2a,
                thd2: thd2a,
                cmd1: cmd1a,
                cmd2: cmd2a,
                arrival_mask: maska,
                label_mask: laba,
                event: eva,
                substep: suba,
                labels: labelsa,
                label_speed: speeda,
            },
            View {
                th1: th1b,
                thd1: thd1b,
                th2: th2b,
                thd2: thd2b,
                cmd1: cmd1b,
                cmd2: cmd2b,
                arrival_mask: maskb,
                label_mask: labb,
                event: evb,
                substep: subb,
                labels: labelsb,
                label_speed: speedb,
            },
        )
    }
}

/// The world's geometry in f32, as the kernel uses it.
#[derive(Clone, Debug)]
struct Geometry {
    theta1_range: [f32; 2],
    theta2_range: [f32; 2],
    /// (x, y, (radius + link radius)²) of each circle.
    circles: Vec<[f32; 3]>,
    /// The same for the circles link 1 can reach: not those farther from the shoulder than
    /// its length plus their reach (a margin above f32's rounding), whose link-1 test is
    /// false for every state (the default world's two), so that a substep skips it.
    link1_circles: Vec<[f32; 3]>,
    /// (nx, ny, offset + link radius) of each half-plane: a link point p collides when n·p ≤ limit.
    half_planes: Vec<[f32; 3]>,
    destinations: [[f32; 2]; 3],
    tolerance_sq: f32,
}

/// Whether link 1 (the segment from the shoulder at the origin, of length `l1`) can come
/// within `reach` of `center` in the kernel's f32 test. In exact arithmetic it cannot when
/// |center| > l1 + reach; the f32 test's squared distance is within a few ulp of the exact
/// one, so a margin of 1e-3 relative (plus 1e-6 m) on each side leaves no state whose f32 test
/// says hit.
fn link1_can_reach(l1: f64, center: [f64; 2], reach: f64) -> bool {
    let distance = center[0].hypot(center[1]);
    distance - l1 * (1.0 + 1e-3) <= reach * (1.0 + 1e-3) + 1e-6
}

/// The kernel's constants, precomputed in f32 from [`ArmParams`] and an optional [`World`].
#[derive(Clone, Debug)]
pub struct LaneKernel {
    /// [`ArmParams::coefficients`] in f32: M11 = a + 2 b cos θ2, M12 = d + b cos θ2, M22 = d,
    /// h = b sin θ2 (SPEC §1.2).
    a: f32,
    b: f32,
    d: f32,
    /// G1 = ga sin θ1 + gb sin(θ1+θ2), G2 = gb sin(θ1+θ2).
    ga: f32,
    gb: f32,
    k1: [f32; 2],
    k2: [f32; 2],
    h: f32,
    substeps: u32,
    l1: f32,
    l2: f32,
    geometry: Option<Geometry>,
    choice: Choice,
    /// A batch (or the lanes in use of [`LaneKernel::step_some`]) of at most this many lanes
    /// runs them one at a time in the width-1 build: a lone arm need not pay for a chunk's
    /// other lanes. Measured at start-up (`arm::choice`, which also gives `LaneKernel::new`:
    /// the measurement runs this kernel, so the choice is made above it).
    solo: usize,
}

/// Smallest number of arms worth handing to another thread.
const MIN_SPLIT: usize = 4 * W16;

impl LaneKernel {
    /// The kernel for this arm, run with `choice` (one this CPU can run).
    pub(crate) fn with_choice_of(arm: &ArmParams, world: Option<&World>, choice: Choice) -> Self {
        let p = arm;
        let geometry = world.map(|w| {
            let reach = |c: &Circle| c.radius + w.link_radius;
            let lanes = |c: &Circle| [c.center[0] as f32, c.center[1] as f32, (reach(c) * reach(c)) as f32];
            Geometry {
                theta1_range: w.theta1_range.map(|v| v as f32),
                theta2_range: w.theta2_range.map(|v| v as f32),
                circles: w.circles.iter().map(lanes).collect(),
                link1_circles: w.circles.iter().filter(|&c| link1_can_reach(p.l1, c.center, reach(c))).map(lanes).collect(),
                half_planes: w
                    .half_planes
                    .iter()
                    .map(|hp| [hp.normal[0] as f32, hp.normal[1] as f32, (hp.offset + w.link_radius) as f32])
                    .collect(),
                destinations: w.destinations.map(|d| d.map(|v| v as f32)),
                tolerance_sq: (w.tolerance * w.tolerance) as f32,
            }
        });
        let k = p.coefficients();
        Self {
            a: k.a as f32,
            b: k.b as f32,
            d: k.d as f32,
            ga: k.ga as f32,
            gb: k.gb as f32,
            k1: p.k1.map(|v| v as f32),
            k2: p.k2.map(|v| v as f32),
            h: p.substep as f32,
            substeps: p.substeps(),
            l1: p.l1 as f32,
            l2: p.l2 as f32,
            geometry,
            choice,
            solo: 0,
        }
    }

    /// The same kernel with another bound for the width-1 path (for tests and benchmarks:
    /// 0 never takes it, `usize::MAX` always). Results are bit-identical.
    pub fn with_solo(mut self, solo: usize) -> Self {
        self.solo = solo;
        self
    }

    /// The bound for the width-1 path.
    pub fn solo(&self) -> usize {
        self.solo
    }

    /// The same kernel with another instruction set and lane width (for tests and
    /// benchmarks); an instruction set the CPU lacks falls back to Generic. Results are
    /// bit-identical.
    pub fn with_choice(mut self, choice: Choice) -> Self {
        self.choice = choice;
        self
    }

    /// The instruction set and lane width this kernel runs.
    pub fn choice(&self) -> Choice {
        self.choice
    }

    /// RK4 substeps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// One control period for every arm of the batch, on the calling thread.
    pub fn step(&self, batch: &mut ArmBatch) {
        self.period(batch.view());
    }

    /// A view's period: lane by lane in the width-1 build when it is small, else in chunks.
    fn period(&self, view: View<'_>) {
        if view.len() <= self.solo {
            period_x1(self.choice.isa, self, view);
        } else {
            period_dispatch(self, view);
        }
    }

    /// One control period for the arms with `in_use[i]` set, on the calling thread; the other
    /// lanes' outputs are unspecified (their state may or may not move). With few lanes in use
    /// (at most [`LaneKernel::solo`]) each runs alone in the width-1 build and the others are
    /// skipped; otherwise the whole batch runs in chunks. A lane's result is the same bits
    /// either way.
    pub fn step_some(&self, batch: &mut ArmBatch, in_use: impl Fn(usize) -> bool) {
        let n = batch.len();
        let used = (0..n).filter(|&i| in_use(i)).count();
        if used > self.solo || used == n {
            return self.step(batch);
        }
        let mut view = batch.view();
        for i in (0..n).filter(|&i| in_use(i)) {
            period_x1(self.choice.isa, self, view.lane(i));
        }
    }

    /// One control period for every arm of the batch, split over rayon's current pool.
    pub fn step_par(&self, batch: &mut ArmBatch) {
        self.step_split(batch.view());
    }

    fn step_split(&self, view: View<'_>) {
        if view.len() < 2 * MIN_SPLIT {
            self.period(view);
        } else {
            // Split on a chunk boundary; the split points do not change any lane's result.
            let mid = (view.len() / 2).div_ceil(W16) * W16;
            let (left, right) = view.split_at(mid);
            rayon::join(|| self.step_split(left), || self.step_split(right));
        }
    }
}

/// One period of every arm of `view`, in chunks of the kernel's lane width, compiled for its
/// instruction set.
fn period_dispatch(kernel: &LaneKernel, view: View<'_>) {
    match kernel.choice.lanes {
        #[cfg(target_arch = "x86_64")]
        W16 if kernel.choice.isa == Isa::Avx512 => match Avx512::detect() {
            Some(cpu) => period_zmm(cpu, kernel, view),
            None => period_x16(kernel.choice.isa, kernel, view),
        },
        W16 => period_x16(kernel.choice.isa, kernel, view),
        _ => period_x8(kernel.choice.isa, kernel, view),
    }
}

multiversion!(fn period_x1(kernel: &LaneKernel, view: View<'_>) => period_all1);
multiversion!(fn period_x8(kernel: &LaneKernel, view: View<'_>) => period_all8);
multiversion!(fn period_x16(kernel: &LaneKernel, view: View<'_>) => period_all16);

/// The width-1 build: the same source on one lane, the lone arm's path (its operations those
/// of every lane of a chunk, so its bits too).
#[inline(always)]
fn period_all1(kernel: &LaneKernel, view: View<'_>) {
    period_all::<1, F32s<1>>(kernel, view)
}

#[inline(always)]
fn period_all8(kernel: &LaneKernel, view: View<'_>) {
    period_all::<W, F32s<W>>(kernel, view)
}

#[inline(always)]
fn period_all16(kernel: &LaneKernel, view: View<'_>) {
    period_all::<W16, F32s<W16>>(kernel, view)
}

/// The AVX-512 build at 16 lanes: the same source on `Zmm` registers (bit-identical to the
/// lane arrays, `tests/it/physics.rs`), which keep every value of a chunk's RK4 chain in a
/// register where LLVM's vectoriser keeps the 16-lane arrays in memory.
#[cfg(target_arch = "x86_64")]
fn period_zmm(_cpu: Avx512, kernel: &LaneKernel, view: View<'_>) {
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
    fn build(kernel: &LaneKernel, view: View<'_>) {
        period_all::<W16, Zmm>(kernel, view)
    }
    // SAFETY: the token proves that the CPU has the features `build` is compiled for.
    unsafe { build(kernel, view) }
}

#[inline(always)]
fn period_all<const N: usize, V: Lanes<N>>(kernel: &LaneKernel, mut view: View<'_>) {
    let n = view.len();
    let mut start = 0;
    while start < n {
        let lanes = (n - start).min(N);
        period_chunk::<N, V>(kernel, &mut view, start, lanes);
        start += lanes;
    }
}

/// Lane values of one RK4 evaluation point: the state and its trigonometry.
#[derive(Clone, Copy)]
struct Point<V> {
    th1: V,
    thd1: V,
    th2: V,
    thd2: V,
    s1: V,
    c1: V,
    s2: V,
    c2: V,
}

impl<V> Point<V> {
    #[inline(always)]
    fn new<const N: usize>(th1: V, thd1: V, th2: V, thd2: V) -> Point<V>
    where
        V: Lanes<N>,
    {
        let (s1, c1) = sincos(th1);
        let (s2, c2) = sincos(th2);
        Point { th1, thd1, th2, thd2, s1, c1, s2, c2 }
    }

    /// z + f·k for a derivative k = (θ̇1, θ̈1, θ̇2, θ̈2).
    #[inline(always)]
    fn shifted<const N: usize>(&self, f: V, k: &Deriv<V>) -> Point<V>
    where
        V: Lanes<N>,
    {
        Point::new(self.th1 + f * k.0, self.thd1 + f * k.1, self.th2 + f * k.2, self.thd2 + f * k.3)
    }

    #[inline(always)]
    fn select<const N: usize>(m: V::Mask, a: &Point<V>, b: &Point<V>) -> Point<V>
    where
        V: Lanes<N>,
    {
        let s = |x: V, y: V| V::select(m, x, y);
        Point {
            th1: s(a.th1, b.th1),
            thd1: s(a.thd1, b.thd1),
            th2: s(a.th2, b.th2),
            thd2: s(a.thd2, b.thd2),
            s1: s(a.s1, b.s1),
            c1: s(a.c1, b.c1),
            s2: s(a.s2, b.s2),
            c2: s(a.c2, b.c2),
        }
    }

    /// sin and cos of θ1 + θ2.
    #[inline(always)]
    fn s12_c12<const N: usize>(&self) -> (V, V)
    where
        V: Lanes<N>,
    {
        (self.s1 * self.c2 + self.c1 * self.s2, self.c1 * self.c2 - self.s1 * self.s2)
    }
}

/// (θ̇1, θ̈1, θ̇2, θ̈2).
#[derive(Clone, Copy)]
struct Deriv<V>(V, V, V, V);

impl<V> Deriv<V> {
    /// self + f·k, component by component.
    #[inline(always)]
    fn plus<const N: usize>(&self, f: V, k: &Deriv<V>) -> Deriv<V>
    where
        V: Lanes<N>,
    {
        Deriv(self.0 + f * k.0, self.1 + f * k.1, self.2 + f * k.2, self.3 + f * k.3)
    }
}

/// dz/dt at a point, with the servo torque recomputed from that point (SPEC §1.2–§1.3).
#[inline(always)]
fn derivative<const N: usize, V: Lanes<N>>(k: &LaneKernel, z: &Point<V>, ref1: V, ref2: V) -> Deriv<V> {
    let sp = V::splat;
    let (s12, _) = z.s12_c12();
    let m11 = sp(k.a) + sp(2.0 * k.b) * z.c2;
    let m12 = sp(k.d) + sp(k.b) * z.c2;
    let m22 = sp(k.d);
    let h = sp(k.b) * z.s2;
    let tau1 = sp(k.k1[0]) * (ref1 - z.th1) - sp(k.k2[0]) * z.thd1;
    let tau2 = sp(k.k1[1]) * (ref2 - z.th2) - sp(k.k2[1]) * z.thd2;
    let g2 = sp(k.gb) * s12;
    let g1 = sp(k.ga) * z.s1 + g2;
    // rhs = τ − c − G with c = [−h (2 θ̇1 θ̇2 + θ̇2²), h θ̇1²].
    let rhs1 = tau1 + h * (sp(2.0) * z.thd1 * z.thd2 + z.thd2 * z.thd2) - g1;
    let rhs2 = tau2 - h * z.thd1 * z.thd1 - g2;
    let inv_det = sp(1.0) / (m11 * m22 - m12 * m12);
    Deriv(z.thd1, (m22 * rhs1 - m12 * rhs2) * inv_det, z.thd2, (m11 * rhs2 - m12 * rhs1) * inv_det)
}

/// The lanes of a point in contact with something: per link (the joint limits, circles and
/// half-planes), and at each destination that the lane's masks check.
struct Hits<M> {
    link1: M,
    link2: M,
    /// Within the tolerance of destination k (only lanes whose masks check it).
    arrived: [M; 3],
}

impl<M: Copy + BitOr<Output = M>> Hits<M> {
    /// Any destination checked.
    #[inline(always)]
    fn within(&self) -> M {
        self.arrived[0] | self.arrived[1] | self.arrived[2]
    }
}

/// The hits of a point: collisions of either link, arrivals at the destinations in `dest`
/// (a lane's arrival and label masks together).
#[inline(always)]
fn events<const N: usize, V: Lanes<N>>(k: &LaneKernel, g: &Geometry, z: &Point<V>, dest: &[V::Mask; 3]) -> Hits<V::Mask> {
    let sp = V::splat;
    let (s12, c12) = z.s12_c12();
    let (p1x, p1y) = (sp(k.l1) * z.s1, -(sp(k.l1) * z.c1));
    let (vx, vy) = (sp(k.l2) * s12, -(sp(k.l2) * c12));
    let (p2x, p2y) = (p1x + vx, p1y + vy);
    let mut link1 = z.th1.le(sp(g.theta1_range[0])) | z.th1.ge(sp(g.theta1_range[1]));
    let mut link2 = z.th2.le(sp(g.theta2_range[0])) | z.th2.ge(sp(g.theta2_range[1]));
    let (inv_l1_sq, inv_l2_sq) = (sp(1.0 / (k.l1 * k.l1)), sp(1.0 / (k.l2 * k.l2)));
    let (zero, one) = (sp(0.0), sp(1.0));
    for &[cx, cy, reach_sq] in &g.link1_circles {
        let (cx, cy, reach_sq) = (sp(cx), sp(cy), sp(reach_sq));
        // Link 1: the segment from the shoulder (origin) to p1.
        let t = ((cx * p1x + cy * p1y) * inv_l1_sq).max(zero).min(one);
        let (dx, dy) = (t * p1x - cx, t * p1y - cy);
        link1 = link1 | (dx * dx + dy * dy).le(reach_sq);
    }
    for &[cx, cy, reach_sq] in &g.circles {
        let (cx, cy, reach_sq) = (sp(cx), sp(cy), sp(reach_sq));
        // Link 2: the segment from p1 to p2 = p1 + v.
        let t = (((cx - p1x) * vx + (cy - p1y) * vy) * inv_l2_sq).max(zero).min(one);
        let (dx, dy) = (p1x + t * vx - cx, p1y + t * vy - cy);
        link2 = link2 | (dx * dx + dy * dy).le(reach_sq);
    }
    for &[nx, ny, limit] in &g.half_planes {
        let (nx, ny, limit) = (sp(nx), sp(ny), sp(limit));
        // A segment's lowest point along n is an endpoint; the shoulder is known to be free.
        let d1 = nx * p1x + ny * p1y;
        let d2 = nx * p2x + ny * p2y;
        link1 = link1 | d1.le(limit);
        link2 = link2 | d1.min(d2).le(limit);
    }
    let mut arrived = *dest;
    for (a, d) in arrived.iter_mut().zip(&g.destinations) {
        // Only where some lane checks the destination (else every lane's answer is false).
        if a.any() {
            let (dx, dy) = (p2x - sp(d[0]), p2y - sp(d[1]));
            *a = *a & (dx * dx + dy * dy).le(sp(g.tolerance_sq));
        }
    }
    Hits { link1, link2, arrived }
}

/// The event codes of the lanes in `newly`: non-finite before collisions (bits per link)
/// before arrivals (the first destination hit of the lane's arrival mask, `ends`). Out of
/// line: a lane's period ends at most once, and kept in the loop it costs the loop registers.
#[cold]
#[inline(never)]
fn record<const N: usize, M: LaneMask<N>>(
    event: &mut [u8; N],
    substep: &mut [u8; N],
    s: u32,
    newly: M,
    finite: M,
    hits: &Hits<M>,
    ends: &[[bool; N]; 3],
) {
    let (newly, finite, link1, link2) = (newly.to_array(), finite.to_array(), hits.link1.to_array(), hits.link2.to_array());
    let arrived = [hits.arrived[0].to_array(), hits.arrived[1].to_array(), hits.arrived[2].to_array()];
    for i in 0..N {
        if newly[i] {
            let collision = if link1[i] { code::LINK1 } else { 0 } | if link2[i] { code::LINK2 } else { 0 };
            let mut arrival = 0;
            for kk in (0..3).rev() {
                arrival = if arrived[kk][i] && ends[kk][i] { code::ARRIVAL | kk as u8 } else { arrival };
            }
            event[i] = if !finite[i] {
                code::NON_FINITE
            } else if collision != 0 {
                collision
            } else {
                arrival
            };
            substep[i] = s as u8;
        }
    }
}

/// The labels of the lanes in `touched` (within a checked destination at substep state
/// `thd1`, `thd2`): each destination's bit set, and the joint speed kept at a lane's first.
/// Returns the touched lanes whose arrival ends the period (within a destination of their
/// arrival mask, `ends`). Out of line, and the arrival masks in memory: it runs only at the
/// substeps a hand is inside a destination, and the loop keeps only the checked
/// destinations' masks in registers.
#[cold]
#[inline(never)]
fn record_labels<const N: usize, M: LaneMask<N>>(
    labels: &mut [u8; N],
    speed: &mut [f32; N],
    touched: M,
    hits: &Hits<M>,
    ends: &[[bool; N]; 3],
    v1: [f32; N],
    v2: [f32; N],
) -> M {
    let touched = touched.to_array();
    let arrived = [hits.arrived[0].to_array(), hits.arrived[1].to_array(), hits.arrived[2].to_array()];
    let mut arrival = [false; N];
    for i in 0..N {
        if touched[i] {
            if labels[i] == 0 {
                speed[i] = v1[i].abs() + v2[i].abs();
            }
            for (k, arrived) in arrived.iter().enumerate() {
                labels[i] |= u8::from(arrived[i]) << k;
                arrival[i] |= arrived[i] && ends[k][i];
            }
        }
    }
    M::from_array(arrival)
}

/// One control period of lanes `start .. start + lanes` (lanes ≤ N) of the view.
#[inline(always)]
fn period_chunk<const N: usize, V: Lanes<N>>(k: &LaneKernel, v: &mut View<'_>, start: usize, lanes: usize) {
    let end = start + lanes;
    // Padding lanes start done, so they never hold the chunk back; their values are unused.
    let mut padding = [false; N];
    let mut bits = [[false; N]; 3];
    for i in 0..N {
        padding[i] = i >= lanes;
        for (b, bits) in bits.iter_mut().enumerate() {
            bits[i] = i < lanes && v.arrival_mask[start + i] >> b & 1 != 0;
        }
    }
    let mut done = V::Mask::from_array(padding);
    // The destinations checked: those that end the period (`bits`) and those only labelled.
    let mut checked = bits;
    for i in 0..lanes {
        for (b, checked) in checked.iter_mut().enumerate() {
            checked[i] |= v.label_mask[start + i] >> b & 1 != 0;
        }
    }
    let check = [V::Mask::from_array(checked[0]), V::Mask::from_array(checked[1]), V::Mask::from_array(checked[2])];
    // A function, not a closure: a closure is compiled apart from the instruction-set
    // dispatch, and its AVX-512 load then is a call.
    #[inline(always)]
    fn load<const N: usize, V: Lanes<N>>(s: &[f32]) -> V {
        V::from_array(F32s::<N>::load_padded(s, 0.0).0)
    }
    let r = start..end;
    let mut z = Point::new(load(&v.th1[r.clone()]), load(&v.thd1[r.clone()]), load(&v.th2[r.clone()]), load(&v.thd2[r.clone()]));
    let ref1 = z.th1 + load(&v.cmd1[r.clone()]);
    let ref2 = z.th2 + load(&v.cmd2[r]);
    let mut event = [0u8; N];
    let mut substep = [0u8; N];
    let mut labels = [0u8; N];
    let mut label_speed = [0.0f32; N];
    let (hh, h, h6) = (V::splat(0.5 * k.h), V::splat(k.h), V::splat(k.h / 6.0));
    let two = V::splat(2.0);
    for s in 1..=k.substeps {
        if !(!done).any() {
            break;
        }
        // RK4: z + h/6 (k1 + 2 k2 + 2 k3 + k4), the sum kept as it goes (the same additions in
        // the same order as written out) so that only one stage is live at a time: fewer
        // registers, no spills at 16 lanes.
        let k1 = derivative(k, &z, ref1, ref2);
        let mut sum = k1;
        let k2 = derivative(k, &z.shifted(hh, &k1), ref1, ref2);
        sum = sum.plus(two, &k2);
        let k3 = derivative(k, &z.shifted(hh, &k2), ref1, ref2);
        sum = sum.plus(two, &k3);
        let k4 = derivative(k, &z.shifted(h, &k3), ref1, ref2);
        sum = Deriv(sum.0 + k4.0, sum.1 + k4.1, sum.2 + k4.2, sum.3 + k4.3);
        let next = Point::new(z.th1 + h6 * sum.0, z.thd1 + h6 * sum.1, z.th2 + h6 * sum.2, z.thd2 + h6 * sum.3);
        let finite = next.th1.is_finite() & next.thd1.is_finite() & next.th2.is_finite() & next.thd2.is_finite();
        let hits = match &k.geometry {
            Some(g) => events(k, g, &next, &check),
            None => {
                let none = V::Mask::from_array([false; N]);
                Hits { link1: none, link2: none, arrived: [none; 3] }
            }
        };
        // The lanes whose period ends here: a state not finite, or an event. A non-finite
        // lane keeps its last finite state; a lane with an event keeps this one.
        let mut newly = !done & (!finite | hits.link1 | hits.link2);
        let touched = !done & finite & hits.within();
        if touched.any() {
            newly = newly | record_labels(&mut labels, &mut label_speed, touched, &hits, &bits, next.thd1.to_array(), next.thd2.to_array());
        }
        z = Point::select(!done & finite, &next, &z);
        if newly.any() {
            record(&mut event, &mut substep, s, newly, finite, &hits, &bits);
            done = done | newly;
        }
    }
    for (x, s) in [(z.th1, &mut *v.th1), (z.thd1, &mut *v.thd1), (z.th2, &mut *v.th2), (z.thd2, &mut *v.thd2)] {
        F32s(x.to_array()).store(&mut s[start..end]);
    }
    v.event[start..end].copy_from_slice(&event[..lanes]);
    v.substep[start..end].copy_from_slice(&substep[..lanes]);
    v.labels[start..end].copy_from_slice(&labels[..lanes]);
    v.label_speed[start..end].copy_from_slice(&label_speed[..lanes]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A period of many random arms, with the kernel as built (link 1 tested against the
    /// circles it can reach) and with link 1 tested against every circle: the same states,
    /// events and substeps, bit for bit, under every choice this CPU can run. One world whose
    /// circles link 1 cannot reach (the default), one with a circle it can — and there link 1
    /// must be seen to hit that circle (a collision of link 1 whose final pose puts its
    /// capsule on the added circle), or the comparison would not exercise it.
    #[test]
    fn skipping_the_circles_link1_cannot_reach_changes_no_bit() {
        let arm = ArmParams::default();
        let mut near = World::default();
        let added = Circle { center: [0.3, -0.1], radius: 0.1 };
        near.circles.push(added.clone());
        let mut rng = crate::rng::stream(0x11CC, &[]);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * crate::rng::uniform(&mut rng) as f32;
        for (world, skipped, probe) in [(World::default(), 2, None), (near, 2, Some(added))] {
            let built = LaneKernel::new(&arm, Some(&world));
            let g = built.geometry.as_ref().unwrap();
            assert_eq!(g.circles.len() - g.link1_circles.len(), skipped, "circles link 1 cannot reach");
            let mut every = built.clone();
            let circles = g.circles.clone();
            every.geometry.as_mut().unwrap().link1_circles = circles;
            let n = 4096;
            let mut batch = ArmBatch::new(n);
            for i in 0..n {
                batch.set_state(i, [u(0.6, 5.7), u(-4.0, 4.0), u(-2.4, 2.4), u(-4.0, 4.0)]);
                batch.cmd1[i] = u(-0.3, 0.3);
                batch.cmd2[i] = u(-0.3, 0.3);
                batch.arrival_mask[i] = (u(0.0, 8.0) as u8).min(7);
            }
            let (mut hits, mut link1_on_added) = (0, 0);
            for choice in Choice::available() {
                let (mut a, mut b) = (batch.clone(), batch.clone());
                built.clone().with_choice(choice).step(&mut a);
                every.clone().with_choice(choice).step(&mut b);
                let bits = |x: &ArmBatch| [&x.th1, &x.thd1, &x.th2, &x.thd2].map(|v| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
                assert_eq!(bits(&a), bits(&b), "{choice}: states");
                assert_eq!((&a.event, &a.substep), (&b.event, &b.substep), "{choice}: events");
                hits = a.event.iter().filter(|&&e| e & (code::LINK1 | code::LINK2) != 0).count();
                if let Some(c) = &probe {
                    let touches = |i: usize| {
                        let (p1, _) = crate::arm::world::forward_kinematics(&arm, a.th1[i] as f64, a.th2[i] as f64);
                        crate::arm::world::segment_point_distance_sq(&[0.0, 0.0], &p1, &c.center).sqrt()
                            <= c.radius + world.link_radius + 1e-3
                    };
                    link1_on_added = (0..n).filter(|&i| a.event[i] & code::LINK1 != 0 && touches(i)).count();
                }
            }
            assert!(hits > n / 20, "collisions exercised: {hits} of {n}");
            assert!(probe.is_none() || link1_on_added >= 20, "link 1 on the added circle: {link1_on_added} of {n}");
        }
    }
}
