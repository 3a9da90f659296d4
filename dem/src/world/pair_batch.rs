//! Up to 64 of a slab's touching pairs (and pairs apart whose spring is to be
//! cleared), written in by the pick and their velocities gathered, one array
//! per quantity, so that their contact law runs in SIMD lanes: a contact per
//! lane,
//! the law compiled for AVX-512 and for AVX2, picked at run time where the CPU
//! has them, and for the build's baseline otherwise. A lane does what the
//! scalar law does, operation by operation (no fused multiply–add, nothing
//! reordered; square root and division are exactly rounded in every width),
//! so every path gives bitwise the same forces and springs; a contact that
//! slides is finished on its own, by the same operations. The forces are then
//! added to the spheres' sums in the pairs' order, as one pair at a time would.
// Unsafe code of the engine (with `prefetch`): calling the law compiled for
// a CPU feature, after checking at run time that the CPU has it.
#![allow(unsafe_code)]

use super::contact::{force_couple, geometry, motion, relative_velocity, Geometry};
use super::sizes::Sizes;
use super::span::Spheres;
use crate::law::{form, Coefficients, ContactPair, PreparedLaw};
use nalgebra::Vector3;

/// Contacts per batch: its arrays (about 20 KB) stay in the L1 cache.
const LANES: usize = 64;

/// One quantity of every contact of a batch.
type Column = [f64; LANES];

/// Three columns: a vector quantity.
type Columns = [Column; 3];

/// A slab's pairs: each slot's two spheres, and the first sphere of the span
/// the slab works in.
#[derive(Clone, Copy)]
pub(super) struct SlabRows<'a> {
    /// Each slot's first sphere.
    pub owners: &'a [u32],
    /// Each slot's second sphere.
    pub indices: &'a [u32],
    /// The span's first sphere.
    pub first: u32,
}

impl SlabRows<'_> {
    /// Slot `k`'s two spheres, counted from the span's first.
    pub(super) fn spheres(&self, k: usize) -> (usize, usize) {
        (self.local(self.owners[k]), self.local(self.indices[k]))
    }

    /// Sphere `i`, counted from the span's first.
    #[inline(always)]
    pub(super) fn local(&self, i: u32) -> usize {
        (i - self.first) as usize
    }
}

/// Up to [`LANES`] pairs that touch or hold a spring: what their law reads,
/// then what it gives.
pub(super) struct PairBatch {
    /// Pairs held, in the first lanes (lane `len` may hold a pair offered and
    /// not kept, which the next offer overwrites).
    len: usize,
    /// Each contact's first sphere (its row's), counted from the span's first.
    a: [u32; LANES],
    /// Each contact's second sphere, likewise.
    b: [u32; LANES],
    /// Each contact's spring, as an index into the springs.
    slot: [u32; LANES],
    /// `x_a − x_b`, m.
    d: Columns,
    /// `v_a − v_b`, m/s.
    v: Columns,
    /// `ω_a`, rad/s.
    wa: Columns,
    /// `ω_b`, rad/s.
    wb: Columns,
    /// `r_a`, `r_b`, m (kept only for spheres of their own sizes).
    ra: Column,
    rb: Column,
    /// `m_a`, `m_b`, kg (likewise).
    ma: Column,
    mb: Column,
    /// The tangential spring: read in, advanced by the law, m (that of a
    /// pair whose force does not count is cleared in the scatter).
    spring: Columns,
    /// The unit normal from `b` to `a`.
    normal: Columns,
    /// The overlap, m.
    overlap: Column,
    /// The approach speed, m/s.
    approach: Column,
    /// The slip, m/s.
    slip: Columns,
    /// The law's coefficients `k_n`, `γ_n`, `k_t`, `γ_t`.
    kn: Column,
    gn: Column,
    kt: Column,
    gt: Column,
    /// The force of `b` on `a`, N.
    force: Columns,
    /// Its couple `n × F_t`, N.
    couple: Columns,
    /// Whether the force counts (the spheres overlap at a nonzero distance).
    counts: [bool; LANES],
    /// Whether the contact slides (1, else 0: kept as wide as the lanes,
    /// so that the loop that sets it runs in them).
    sliding: [u64; LANES],
}

/// Which compiled law a batch runs: made only here, after checking that the
/// CPU has its features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Lanes(Width);

/// The widths the law is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Width {
    /// The build's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2 (four lanes of f64).
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512 (eight lanes of f64).
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Lanes {
    /// The widest this CPU runs.
    pub(super) fn detect() -> Self {
        Self(*Self::widths().last().unwrap_or(&Width::Baseline))
    }

    /// What it is, in words.
    pub(super) fn name(self) -> &'static str {
        match self.0 {
            Width::Baseline => "the build's baseline",
            #[cfg(target_arch = "x86_64")]
            Width::Avx2 => "AVX2, 4 lanes of f64",
            #[cfg(target_arch = "x86_64")]
            Width::Avx512 => "AVX-512, 8 lanes of f64",
        }
    }

    /// Every width this CPU runs.
    #[cfg(test)]
    pub(super) fn available() -> Vec<Self> {
        Self::widths().into_iter().map(Self).collect()
    }

    /// Every width this CPU runs, narrowest first.
    fn widths() -> Vec<Width> {
        let mut all = vec![Width::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                all.push(Width::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
            {
                all.push(Width::Avx512);
            }
        }
        all
    }
}

/// Lane `k` of three columns, as a vector.
#[inline(always)]
fn lane(columns: &Columns, k: usize) -> Vector3<f64> {
    Vector3::new(columns[0][k], columns[1][k], columns[2][k])
}

/// Sets lane `k` of three columns to `value`.
#[inline(always)]
fn put(columns: &mut Columns, k: usize, value: Vector3<f64>) {
    for (column, x) in columns.iter_mut().zip(value.iter()) {
        column[k] = *x;
    }
}

impl PairBatch {
    /// An empty batch, on the heap.
    pub(super) fn new() -> Box<Self> {
        let zero = [[0.0; LANES]; 3];
        Box::new(Self {
            len: 0,
            a: [0; LANES],
            b: [0; LANES],
            slot: [0; LANES],
            d: zero,
            v: zero,
            wa: zero,
            wb: zero,
            ra: [0.0; LANES],
            rb: [0.0; LANES],
            ma: [0.0; LANES],
            mb: [0.0; LANES],
            spring: zero,
            normal: zero,
            overlap: [0.0; LANES],
            approach: [0.0; LANES],
            slip: zero,
            kn: [0.0; LANES],
            gn: [0.0; LANES],
            kt: [0.0; LANES],
            gt: [0.0; LANES],
            force: zero,
            couple: zero,
            counts: [false; LANES],
            sliding: [0; LANES],
        })
    }

    /// Writes slot `slot` of a slab's pairs to the next lane: its spheres
    /// (counted from the span's first), `d = x_a − x_b` and its spring; the
    /// lane is kept only if `keep`, so a pick needs no branch. Gives whether
    /// the batch is full, to be [`run`](Self::run) before the next offer
    /// (an offer to a full batch panics).
    #[inline(always)]
    pub(super) fn offer(
        &mut self,
        (slot, a, b): (usize, usize, usize),
        d: Vector3<f64>,
        spring: Vector3<f64>,
        keep: bool,
    ) -> bool {
        let k = self.len;
        self.a[k] = a as u32;
        self.b[k] = b as u32;
        self.slot[k] = slot as u32;
        put(&mut self.d, k, d);
        put(&mut self.spring, k, spring);
        self.len += usize::from(keep);
        self.len == LANES
    }

    /// Whether it holds no pair.
    pub(super) fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The pairs held, then none: their spheres' motion (and sizes) read from
    /// `p`, their law run as `lanes` says, their springs written back to the
    /// slab's `springs` and their forces added to `p`'s sums in order.
    #[inline(always)]
    pub(super) fn run(
        &mut self,
        (p, sizes): (&mut impl Spheres, impl Sizes),
        springs: &mut [Vector3<f64>],
        (lanes, law): (Lanes, PreparedLaw),
        dt: f64,
    ) {
        self.gather((&*p, sizes));
        self.work(lanes, (law, sizes), dt);
        self.scatter(springs, p);
        self.len = 0;
    }

    /// Reads the held pairs' velocities from `p` (and their sizes, for
    /// spheres of their own sizes).
    #[inline(always)]
    fn gather(&mut self, (p, sizes): (&impl Spheres, impl Sizes)) {
        for k in 0..self.len.min(LANES) {
            let (a, b) = (self.a[k] as usize, self.b[k] as usize);
            put(&mut self.v, k, p.velocity(a) - p.velocity(b));
            put(&mut self.wa, k, p.angular_velocity(a));
            put(&mut self.wb, k, p.angular_velocity(b));
            if sizes.one().is_none() {
                self.ra[k] = p.radius(a);
                self.rb[k] = p.radius(b);
                self.ma[k] = p.mass(a);
                self.mb[k] = p.mass(b);
            }
        }
    }

    /// Writes the springs back to `springs` and adds each force that counts
    /// to both spheres' sums in `p`, in order.
    #[inline(always)]
    fn scatter(&self, springs: &mut [Vector3<f64>], p: &mut impl Spheres) {
        for k in 0..self.len.min(LANES) {
            let column = |columns: &Columns| lane(columns, k);
            // A spring of a pair whose force does not count is cleared.
            springs[self.slot[k] as usize] = if self.counts[k] {
                column(&self.spring)
            } else {
                Vector3::zeros()
            };
            if self.counts[k] {
                let (force, couple) = (column(&self.force), column(&self.couple));
                let on_a = p.sum_mut(self.a[k] as usize);
                on_a.force += force;
                on_a.couple += couple;
                let on_b = p.sum_mut(self.b[k] as usize);
                on_b.force -= force;
                on_b.couple += couple;
            }
        }
    }

    /// The law over the batch, compiled as `lanes` says, for the law's form,
    /// the spheres' sizes as `sizes` says (as the gather had them).
    fn work(&mut self, lanes: Lanes, (law, sizes): (PreparedLaw, impl Sizes), dt: f64) {
        match law.form() {
            form::CHRONO => self.work_as::<{ form::CHRONO }>(lanes, (law, sizes), dt),
            form::CHRONO_PULLING => {
                self.work_as::<{ form::CHRONO_PULLING }>(lanes, (law, sizes), dt)
            }
            form::MATERIAL_SPRING_CAP => {
                self.work_as::<{ form::MATERIAL_SPRING_CAP }>(lanes, (law, sizes), dt)
            }
            _ => self.work_as::<{ form::MATERIAL_TOTAL_CAP }>(lanes, (law, sizes), dt),
        }
    }

    /// The law of form `FORM` over the batch, compiled as `lanes` says.
    fn work_as<const FORM: u8>(
        &mut self,
        lanes: Lanes,
        (law, sizes): (PreparedLaw, impl Sizes),
        dt: f64,
    ) {
        match lanes.0 {
            Width::Baseline => self.work_lanes::<FORM>(law, sizes, dt),
            // SAFETY: a `Lanes` of AVX2 is made only where `Lanes::widths`
            // found it on this CPU.
            #[cfg(target_arch = "x86_64")]
            Width::Avx2 => unsafe { self.work_avx2::<FORM>(law, sizes, dt) },
            // SAFETY: as above, AVX-512F, DQ and VL.
            #[cfg(target_arch = "x86_64")]
            Width::Avx512 => unsafe { self.work_avx512::<FORM>(law, sizes, dt) },
        }
    }

    /// The law, compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn work_avx2<const FORM: u8>(&mut self, law: PreparedLaw, sizes: impl Sizes, dt: f64) {
        self.work_lanes::<FORM>(law, sizes, dt)
    }

    /// The law, compiled for AVX-512.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    fn work_avx512<const FORM: u8>(&mut self, law: PreparedLaw, sizes: impl Sizes, dt: f64) {
        self.work_lanes::<FORM>(law, sizes, dt)
    }

    /// Contact `k`'s coefficients.
    #[inline(always)]
    fn coefficients(&self, k: usize) -> Coefficients {
        Coefficients {
            kn: self.kn[k],
            gn: self.gn[k],
            kt: self.kt[k],
            gt: self.gt[k],
        }
    }

    /// Contact `k`'s overlap, approach speed and slip.
    #[inline(always)]
    fn overlap_and_motion(&self, k: usize) -> (f64, f64, Vector3<f64>) {
        (self.overlap[k], self.approach[k], lane(&self.slip, k))
    }

    /// The law of every contact held, in three loops over the columns (the
    /// geometry; the motion and the coefficients; the force), which the
    /// compiler runs in as many lanes as the caller's features give (with
    /// one size, what depends on the sizes alone is worked out once); then
    /// the contacts that slide, one at a time, so that the slide's square
    /// root and division are not worked out in every lane. Three short
    /// loops ran 2–3 % faster on the small kit bed than one of it all (each
    /// of whose lanes waited out a chain of three square roots and two
    /// divisions), and finishing the slides apart 1–2 % more
    /// (`docs/PERFORMANCE.md`).
    #[inline(always)]
    fn work_lanes<const FORM: u8>(&mut self, law: PreparedLaw, sizes: impl Sizes, dt: f64) {
        let held = self.len.min(LANES);
        let size = |batch: &Self, k: usize| match sizes.one() {
            Some(one) => (one.radius, one.radius, one.mass, one.mass),
            None => (batch.ra[k], batch.rb[k], batch.ma[k], batch.mb[k]),
        };
        for k in 0..held {
            let (ra, rb, _, _) = size(self, k);
            let Geometry { n, overlap, counts } = geometry(lane(&self.d, k), ra, rb);
            put(&mut self.normal, k, n);
            self.overlap[k] = overlap;
            self.counts[k] = counts;
        }
        for k in 0..held {
            let (ra, rb, ma, mb) = size(self, k);
            let normal = lane(&self.normal, k);
            let mut spring = lane(&self.spring, k);
            let spins = ((lane(&self.wa, k), ra), (lane(&self.wb, k), rb));
            let relative = relative_velocity(lane(&self.v, k), spins.0, spins.1, normal);
            let (approach, slip) = motion(normal, relative, &mut spring);
            let pair = ContactPair::spheres(ra, ma, rb, mb);
            let c = law.advance::<FORM>(pair, self.overlap[k], slip, &mut spring, dt);
            put(&mut self.spring, k, spring);
            put(&mut self.slip, k, slip);
            self.approach[k] = approach;
            (self.kn[k], self.gn[k], self.kt[k], self.gt[k]) = (c.kn, c.gn, c.kt, c.gt);
        }
        for k in 0..held {
            let motion = self.overlap_and_motion(k);
            let trial = law.trial::<FORM>(self.coefficients(k), motion, &lane(&self.spring, k));
            self.sliding[k] = u64::from(trial.slides());
            let f = force_couple(lane(&self.normal, k), trial.normal, trial.tangential);
            put(&mut self.force, k, f.force);
            put(&mut self.couple, k, f.couple);
        }
        // Those that slide, one at a time.
        for k in 0..held {
            if self.sliding[k] != 0 {
                let (coefficients, motion) = (self.coefficients(k), self.overlap_and_motion(k));
                let mut spring = lane(&self.spring, k);
                let result = law.force_with::<FORM>(coefficients, motion, &mut spring);
                let f = force_couple(lane(&self.normal, k), result.normal_n, result.tangential_n);
                put(&mut self.spring, k, spring);
                put(&mut self.force, k, f.force);
                put(&mut self.couple, k, f.couple);
            }
        }
    }
}
