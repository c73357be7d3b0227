//! The filter's small exact problem: the command nearest the nominal one that meets a
//! body's half-spaces, with its force and its torque each within its own limit (SPEC §11).
//!
//! In units of the limits, `u = a / a_max` and `w = τ / τ_max`, it is
//!
//! ```text
//! minimise ½|u - u₀|² + ½|w - w₀|²   subject to   |u| ≤ 1,  |w| ≤ 1,  pₖ·u + qₖ·w ≥ bₖ
//! ```
//!
//! a strictly convex problem in 6-D with at most a handful of half-spaces. It is solved
//! through its dual: for multipliers `λ ≥ 0`, the inner minimum over the two balls is in
//! closed form (`u = proj(u₀ + Σ λₖ pₖ)`, and the same for `w`), so the dual is a smooth
//! concave function of a few variables, maximised here by projected Newton steps with a
//! backtracking line search (and a projected gradient step, which always ascends, where
//! Newton's does not). It ends with a certificate either way:
//!
//! - **optimal**: the point is feasible and the multipliers meet the KKT conditions, to a
//!   tolerance of 1e-6 of the limits;
//! - **infeasible**: multipliers with `λ·b > |Σ λₖ pₖ| + |Σ λₖ qₖ|` (Farkas), which no point
//!   of the two balls can meet. The body then misses them all by as little as it can:
//!   the rows that can be relaxed ([`Problem::push`], not [`Problem::push_hard`]) are
//!   lowered together by the least amount that makes the problem feasible (found by
//!   bisection, each step solved as above from the multipliers of the last step that could
//!   be met), and the nearest point of that problem is the command.

use arrayvec::ArrayVec;
use glam::DVec3;

/// The most half-spaces one problem holds.
pub const MAX_ROWS: usize = 16;

/// How the problem ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The nominal command met every half-space.
    Untouched,
    /// The nearest command that meets every half-space.
    Optimal,
    /// No command within the limits meets them all (proven, or not settled within the
    /// iteration budget): the most the multipliers ask for.
    Infeasible,
}

/// One half-space in the units of the limits: `p·u + q·w ≥ b`, with `|p|² + |q|² = 1`
/// (or both zero).
#[derive(Clone, Copy, Debug)]
struct Row {
    p: DVec3,
    q: DVec3,
    b: f64,
    /// Kept as it is when the problem is infeasible (a row the nominal point meets).
    hard: bool,
}

impl Row {
    /// How far `(u, w)` falls short of the row: `b - p·u - q·w`, positive where it misses.
    fn shortfall(&self, u: DVec3, w: DVec3) -> f64 {
        self.b - self.p.dot(u) - self.q.dot(w)
    }
}

/// The problem: the nominal point, already within the two balls, and its rows.
#[derive(Clone, Debug)]
pub struct Problem {
    u0: DVec3,
    w0: DVec3,
    /// Filled as it is pushed: a full array of rows, zeroed for every body at every step,
    /// cost more than the filter's work where nothing asks for it.
    rows: ArrayVec<Row, MAX_ROWS>,
}

/// Feasibility and complementarity tolerance, in units of the limits.
const TOLERANCE: f64 = 1e-6;
/// Newton iterations before the problem is given up as not settled.
const ITERATIONS: usize = 100;

fn project(y: DVec3) -> DVec3 {
    let length = y.length();
    if length > 1.0 { y / length } else { y }
}

impl Problem {
    /// A problem whose nominal point is `(u0, w0)`, projected into the balls.
    #[must_use]
    pub fn new(u0: DVec3, w0: DVec3) -> Self {
        Self {
            u0: project(u0),
            w0: project(w0),
            rows: ArrayVec::new(),
        }
    }

    /// The nominal point, within the balls.
    #[must_use]
    pub fn nominal(&self) -> (DVec3, DVec3) {
        (self.u0, self.w0)
    }

    /// Adds `p·u + q·w ≥ b`, a row that is relaxed with the others when they cannot all
    /// be met. Returns `false`, and adds nothing, when the problem is full.
    pub fn push(&mut self, p: DVec3, q: DVec3, b: f64) -> bool {
        self.add(p, q, b, false)
    }

    /// Adds `p·u + q·w ≥ b`, a row that the nominal point meets and that is never relaxed.
    pub fn push_hard(&mut self, p: DVec3, q: DVec3, b: f64) -> bool {
        self.add(p, q, b, true)
    }

    fn add(&mut self, p: DVec3, q: DVec3, b: f64, hard: bool) -> bool {
        if self.rows.is_full() {
            return false;
        }
        let scale = (p.length_squared() + q.length_squared()).sqrt();
        let scale = if scale > 0.0 { scale } else { 1.0 };
        self.rows.push(Row {
            p: p / scale,
            q: q / scale,
            b: b / scale,
            hard,
        });
        true
    }

    fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// The inner minimiser for multipliers `λ`, and the dual's gradient there (each row's
    /// shortfall).
    fn inner(&self, lambda: &[f64]) -> (DVec3, DVec3, DVec3, DVec3, [f64; MAX_ROWS]) {
        let (mut yu, mut yw) = (self.u0, self.w0);
        for (row, &l) in self.rows().iter().zip(lambda) {
            yu += l * row.p;
            yw += l * row.q;
        }
        let (u, w) = (project(yu), project(yw));
        let mut shortfall = [0.0; MAX_ROWS];
        for (s, row) in shortfall.iter_mut().zip(self.rows()) {
            *s = row.shortfall(u, w);
        }
        (yu, yw, u, w, shortfall)
    }

    /// The dual function at `λ`.
    fn dual(&self, lambda: &[f64]) -> f64 {
        let (_, _, u, w, shortfall) = self.inner(lambda);
        let mut value = 0.5 * ((u - self.u0).length_squared() + (w - self.w0).length_squared());
        for (&l, &s) in lambda.iter().zip(&shortfall) {
            value += l * s;
        }
        value
    }

    /// Whether `λ` proves that no point of the balls meets every row: `λ·b` beyond the
    /// most `Σ λₖ (pₖ·u + qₖ·w)` can be.
    fn certifies_infeasible(&self, lambda: &[f64]) -> bool {
        let (mut pu, mut qw, mut lb, mut size) = (DVec3::ZERO, DVec3::ZERO, 0.0, 0.0);
        for (row, &l) in self.rows().iter().zip(lambda) {
            pu += l * row.p;
            qw += l * row.q;
            lb += l * row.b;
            size += l;
        }
        size > 0.0 && lb - pu.length() - qw.length() > TOLERANCE * size
    }

    /// Solves the problem: the point and how it ended (see the module's doc).
    #[must_use]
    pub fn solve(&self) -> (DVec3, DVec3, Outcome) {
        let first = self.nearest(&[0.0; MAX_ROWS]);
        if first.outcome != Outcome::Infeasible {
            return (first.u, first.w, first.outcome);
        }
        // The least common relaxation of the soft rows that can be met, by bisection. The
        // nominal point meets every row once the soft ones are lowered by the most it falls
        // short of them (it meets the hard ones): that is where the search starts.
        let lowered = |by: f64| {
            let mut relaxed = self.clone();
            for row in relaxed.rows.iter_mut().filter(|r| !r.hard) {
                row.b -= by;
            }
            relaxed
        };
        let (u0, w0) = (self.u0, self.w0);
        let (mut low, mut high) = (
            0.0,
            self.rows()
                .iter()
                .filter(|r| !r.hard)
                .map(|r| r.shortfall(u0, w0))
                .fold(0.0, f64::max),
        );
        let mut best = lowered(high).nearest(&[0.0; MAX_ROWS]);
        for _ in 0..40 {
            let middle = 0.5 * (low + high);
            // From the multipliers of the last relaxation that could be met: one probe's
            // rows are the last one's, moved a little, and Newton needs few steps from there.
            let attempt = lowered(middle).nearest(&best.multipliers);
            if attempt.outcome == Outcome::Infeasible {
                low = middle;
            } else {
                (high, best) = (middle, attempt);
            }
            if high - low < TOLERANCE {
                break;
            }
        }
        (best.u, best.w, Outcome::Infeasible)
    }

    /// The nearest point that meets every row, from the multipliers `start`, or
    /// `Infeasible` (with the nominal point) when there is none or it did not settle.
    fn nearest(&self, start: &[f64; MAX_ROWS]) -> Nearest {
        let n = self.rows.len();
        // The nominal point's test in its own order (as a shortfall it rounds otherwise).
        if self
            .rows()
            .iter()
            .all(|r| r.p.dot(self.u0) + r.q.dot(self.w0) >= r.b - TOLERANCE)
        {
            return Nearest::nominal(self, Outcome::Untouched, [0.0; MAX_ROWS]);
        }
        let mut lambda = *start;
        // The dual's gradient is Lipschitz with at most the rows' count (unit rows, and
        // a projection's Jacobian is at most the identity): 1/n is an ascent step.
        let gradient_step = 1.0 / n as f64;
        for _ in 0..ITERATIONS {
            let (yu, yw, u, w, shortfall) = self.inner(&lambda[..n]);
            let settled = (0..n).all(|k| {
                shortfall[k] <= TOLERANCE && (lambda[k] == 0.0 || shortfall[k] >= -TOLERANCE)
            });
            if settled {
                return Nearest {
                    u,
                    w,
                    outcome: Outcome::Optimal,
                    multipliers: lambda,
                };
            }
            if self.certifies_infeasible(&lambda[..n]) {
                return Nearest::nominal(self, Outcome::Infeasible, lambda);
            }
            // Newton on the rows that are free to move: a positive multiplier, or a row
            // still short.
            let mut free = [0usize; MAX_ROWS];
            let mut m = 0;
            for k in 0..n {
                if lambda[k] > 0.0 || shortfall[k] > 0.0 {
                    free[m] = k;
                    m += 1;
                }
            }
            let direction = newton_direction(self.rows(), &free[..m], yu, yw, &shortfall);
            let base = self.dual(&lambda[..n]);
            let mut candidate = lambda;
            let mut accepted = false;
            let mut t = first_step(&direction[..m], &lambda[..n]);
            for _ in 0..30 {
                for (j, &k) in free[..m].iter().enumerate() {
                    candidate[k] = (lambda[k] + t * direction[j]).max(0.0);
                }
                let rise: f64 = (0..n)
                    .map(|k| shortfall[k] * (candidate[k] - lambda[k]))
                    .sum();
                if rise > 0.0 && self.dual(&candidate[..n]) >= base + 1e-4 * rise {
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                for k in 0..n {
                    candidate[k] = (lambda[k] + gradient_step * shortfall[k]).max(0.0);
                }
            }
            lambda = candidate;
        }
        Nearest::nominal(self, Outcome::Infeasible, lambda)
    }
}

/// What [`Problem::nearest`] found, and the multipliers it ended with.
struct Nearest {
    u: DVec3,
    w: DVec3,
    outcome: Outcome,
    multipliers: [f64; MAX_ROWS],
}

impl Nearest {
    /// The problem's nominal point.
    fn nominal(problem: &Problem, outcome: Outcome, multipliers: [f64; MAX_ROWS]) -> Self {
        Self {
            u: problem.u0,
            w: problem.w0,
            outcome,
            multipliers,
        }
    }
}

/// The line search's first step along a Newton `direction`: the whole step, unless that
/// would move a multiplier by more than [`REACH`] times the largest of them (at least 1).
/// The Hessian is singular where more rows are free than the six dimensions, or where rows
/// are nearly parallel, and its regularisation then makes the step some 1e7 to 1e10 long.
/// From the whole of such a step, 30 halvings do not reach the region where the dual
/// still rises: the search falls back to a gradient step, and the problem can run out of
/// iterations unsettled.
fn first_step(direction: &[f64], lambda: &[f64]) -> f64 {
    let longest = direction.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    let reach = REACH * lambda.iter().fold(1.0f64, |a, &l| a.max(l));
    if longest > reach {
        reach / longest
    } else {
        1.0
    }
}

/// How far one Newton step may move a multiplier, in units of the largest (at least 1).
const REACH: f64 = 1e3;

/// The Newton direction of the dual on the free rows: `H d = shortfall`, with `H` the
/// (negated) Hessian `Pᵀ J_u P + Qᵀ J_w Q`, lightly regularised so that it can be solved
/// when rows repeat.
fn newton_direction(
    rows: &[Row],
    free: &[usize],
    yu: DVec3,
    yw: DVec3,
    shortfall: &[f64; MAX_ROWS],
) -> [f64; MAX_ROWS] {
    // The Jacobian of the projection onto the unit ball at `y`, applied to `v`.
    let jacobian = |y: DVec3, v: DVec3| {
        let length = y.length();
        if length > 1.0 {
            let unit = y / length;
            (v - unit * unit.dot(v)) / length
        } else {
            v
        }
    };
    let m = free.len();
    let mut h = [[0.0f64; MAX_ROWS]; MAX_ROWS];
    let mut rhs = [0.0f64; MAX_ROWS];
    for (i, &a) in free.iter().enumerate() {
        let (ju, jw) = (jacobian(yu, rows[a].p), jacobian(yw, rows[a].q));
        for (j, &b) in free.iter().enumerate() {
            h[i][j] = rows[b].p.dot(ju) + rows[b].q.dot(jw);
        }
        h[i][i] += 1e-10;
        rhs[i] = shortfall[a];
    }
    solve_symmetric(&mut h, &mut rhs, m);
    rhs
}

/// `start - Σ aₖ bₖ`, subtracting in order.
fn less_products(start: f64, a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(start, |s, (x, y)| s - x * y)
}

/// Solves `h x = rhs` in place for a symmetric positive definite `m × m` block of `h`, by
/// Cholesky; a pivot that vanishes is treated as the regularisation's.
fn solve_symmetric(h: &mut [[f64; MAX_ROWS]; MAX_ROWS], rhs: &mut [f64; MAX_ROWS], m: usize) {
    for j in 0..m {
        let row = h[j];
        let d = less_products(row[j], &row[..j], &row[..j])
            .max(1e-12)
            .sqrt();
        h[j][j] = d;
        for below in &mut h[j + 1..m] {
            below[j] = less_products(below[j], &below[..j], &row[..j]) / d;
        }
    }
    for i in 0..m {
        let mut s = rhs[i];
        for k in 0..i {
            s -= h[i][k] * rhs[k];
        }
        rhs[i] = s / h[i][i];
    }
    for i in (0..m).rev() {
        let mut s = rhs[i];
        for k in i + 1..m {
            s -= h[k][i] * rhs[k];
        }
        rhs[i] = s / h[i][i];
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;

    fn unit(rng: &mut StdRng) -> DVec3 {
        loop {
            let v = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if let Some(u) = v.try_normalize() {
                return u;
            }
        }
    }

    /// The nearest point by Dykstra's alternating projections onto the two balls and each
    /// half-space, in f64 for many rounds: slow, but it converges to the exact projection
    /// whenever the set is not empty.
    fn reference(problem: &Problem, rounds: usize) -> (DVec3, DVec3) {
        let rows = problem.rows();
        let (mut u, mut w) = problem.nominal();
        let mut corrections = vec![(DVec3::ZERO, DVec3::ZERO); rows.len() + 1];
        for _ in 0..rounds {
            // The balls, as one set.
            let (cu, cw) = corrections[rows.len()];
            let (yu, yw) = (u + cu, w + cw);
            (u, w) = (project(yu), project(yw));
            corrections[rows.len()] = (yu - u, yw - w);
            for (k, row) in rows.iter().enumerate() {
                let (cu, cw) = corrections[k];
                let (yu, yw) = (u + cu, w + cw);
                let short = row.shortfall(yu, yw);
                let scale = row.p.length_squared() + row.q.length_squared();
                (u, w) = if short > 0.0 && scale > 0.0 {
                    (yu + row.p * (short / scale), yw + row.q * (short / scale))
                } else {
                    (yu, yw)
                };
                corrections[k] = (yu - u, yw - w);
            }
        }
        (u, w)
    }

    fn random_problem(rng: &mut StdRng) -> Problem {
        let mut problem = Problem::new(
            unit(rng) * rng.random_range(0.0..1.2),
            unit(rng) * rng.random_range(0.0..1.2),
        );
        for _ in 0..rng.random_range(1..=8) {
            let p = unit(rng) * rng.random_range(0.0..1.0);
            let q = unit(rng) * rng.random_range(0.0..1.0);
            problem.push(p, q, rng.random_range(-0.5..0.9));
        }
        problem
    }

    /// On 2,000 random problems: a point claimed optimal is feasible and within 1e-4 of
    /// the reference projection (where that has settled); a problem claimed infeasible is
    /// one the reference cannot meet either, and its point misses the rows by the least
    /// that any point can, to 1e-3.
    #[test]
    fn agrees_with_alternating_projections() {
        let mut rng = StdRng::seed_from_u64(11);
        let (mut optimal, mut infeasible, mut unsettled) = (0, 0, 0);
        let mut largest_gap = 0.0f64;
        let mut least_miss = f64::INFINITY;
        for case in 0..2_000 {
            let problem = random_problem(&mut rng);
            let (u, w, outcome) = problem.solve();
            let (ru, rw) = reference(&problem, 20_000);
            // The most the point misses a row or a ball by.
            let worst = |u: DVec3, w: DVec3| {
                problem
                    .rows()
                    .iter()
                    .map(|r| r.shortfall(u, w))
                    .fold(u.length().max(w.length()) - 1.0, f64::max)
            };
            match outcome {
                Outcome::Untouched => assert_eq!((u, w), problem.nominal()),
                Outcome::Optimal => {
                    optimal += 1;
                    assert!(u.length() <= 1.0 + 1e-9 && w.length() <= 1.0 + 1e-9);
                    assert!(worst(u, w) <= 1e-5, "case {case}: short by {}", worst(u, w));
                    // Where the reference has settled on a feasible point, the two agree;
                    // in a sliver of a set it may not have in 20,000 rounds.
                    if worst(ru, rw) <= 1e-7 {
                        let gap = (u - ru).length() + (w - rw).length();
                        assert!(gap < 1e-4, "case {case}: {gap} from the reference");
                        largest_gap = largest_gap.max(gap);
                    } else {
                        unsettled += 1;
                    }
                }
                Outcome::Infeasible => {
                    infeasible += 1;
                    assert!(
                        worst(ru, rw) > 1e-4,
                        "case {case}: the reference meets every row"
                    );
                    // It misses every row by at most `by`, and no point misses them all
                    // by 1e-3 less (all rows here are soft).
                    let by = worst(u, w);
                    assert!(u.length() <= 1.0 + 1e-9 && w.length() <= 1.0 + 1e-9);
                    let mut less = problem.clone();
                    less.rows.iter_mut().for_each(|r| r.b -= by - 1e-3);
                    let (lu, lw) = reference(&less, 20_000);
                    let short = less
                        .rows()
                        .iter()
                        .map(|r| r.shortfall(lu, lw))
                        .fold(lu.length().max(lw.length()) - 1.0, f64::max);
                    assert!(short > 1e-5, "case {case}: missed by {by}, {short} less");
                    least_miss = least_miss.min(short);
                }
            }
        }
        eprintln!(
            "{optimal} optimal (largest gap {largest_gap:.1e}, reference unsettled on \
             {unsettled}), {infeasible} infeasible (each relaxed by the least, to 1e-3: \
             the reference misses 1e-3 less by at least {least_miss:.1e})"
        );
        // Both kinds are exercised.
        assert!(
            optimal > 200 && infeasible > 200,
            "{optimal} / {infeasible}"
        );
        assert!(
            unsettled * 50 < optimal,
            "the reference settled on {unsettled} of {optimal}"
        );
    }

    /// More rows than the force's three dimensions, none with a torque part (the
    /// constraints of predicted passes, on the centre of mass): the Hessian is singular,
    /// and its regularised Newton steps are some 1e9 long. On 1,000 such problems with a
    /// point well inside every row, each is solved to its optimum, which agrees with the
    /// reference; none is given up as infeasible.
    #[test]
    fn more_rows_than_dimensions_are_solved() {
        let mut rng = StdRng::seed_from_u64(5);
        let mut largest_gap = 0.0f64;
        for case in 0..1_000 {
            let inside = unit(&mut rng) * rng.random_range(0.0..0.8);
            let mut problem = Problem::new(
                unit(&mut rng) * rng.random_range(0.5..1.2),
                unit(&mut rng) * rng.random_range(0.0..1.0),
            );
            for _ in 0..rng.random_range(4..=12) {
                let p = unit(&mut rng);
                problem.push(p, DVec3::ZERO, p.dot(inside) - rng.random_range(0.05..0.3));
            }
            let (u, w, outcome) = problem.solve();
            assert_ne!(outcome, Outcome::Infeasible, "case {case}");
            let (ru, rw) = reference(&problem, 20_000);
            let gap = (u - ru).length() + (w - rw).length();
            assert!(gap < 1e-4, "case {case}: {gap} from the reference");
            largest_gap = largest_gap.max(gap);
        }
        eprintln!("largest gap {largest_gap:.1e}");
    }

    /// A degenerate row (no lever on either part) that asks for something is infeasible
    /// at once; one that asks for nothing is met.
    #[test]
    fn rows_without_a_lever() {
        let mut problem = Problem::new(DVec3::X * 0.5, DVec3::ZERO);
        problem.push(DVec3::ZERO, DVec3::ZERO, -1.0);
        assert_eq!(problem.solve().2, Outcome::Untouched);
        problem.push(DVec3::ZERO, DVec3::ZERO, 0.1);
        assert_eq!(problem.solve().2, Outcome::Infeasible);
    }
}
