//! The step QP of our SQP: a small dense strictly convex QP with two-sided rows, some of them
//! ℓ1-elastic, solved by the Goldfarb–Idnani dual active-set method.
//!
//! ```text
//! minimise ½ pᵀBp + gᵀp + γ Σ_{soft i} dist(r_i(p), [l_i, u_i])     r_i(p) = c_i + a_iᵀp
//! subject to l_i ≤ r_i(p) ≤ u_i for the hard rows
//! ```
//!
//! B is symmetric positive definite (the BFGS matrix). The method (Goldfarb & Idnani 1983)
//! starts from the unconstrained minimiser −B⁻¹g and adds violated rows one at a time, keeping
//! the multipliers of the active rows dual feasible; it works on J = L⁻ᵀQ (B = LLᵀ) and the
//! triangular factor R of the active normals, updated by Givens rotations.
//!
//! Elastic rows are handled in the dual: the multiplier of a soft row is bounded by γ. When a
//! soft row's multiplier reaches γ during a step it leaves the active set for the elastic set,
//! where it keeps the multiplier γ (its penalty acts as a fixed linear term); an elastic row
//! that the primal point moves back inside its bounds is violated in the dual sense and is
//! re-added from its multiplier γ downwards. The primal point never jumps, so the usual
//! finite-termination argument of the dual method carries over.
//!
//! Elastic start: a solve starts with the previous optimal solve's elastic rows (on the same
//! workspace, since the last [`DenseQp::set_warm_rows`], i.e. within one SQP solve) already
//! elastic at their multipliers ±γ, from p = −B⁻¹(g − Σ_E w_i a_i), the minimiser with their
//! penalties as fixed linear terms. That start is dual feasible (the working set is empty), so
//! the method is the same from there; a carried row that is back inside its bounds is
//! re-added from γ downwards like any other. The certified search's certification starts sit at
//! infeasible points and their step QPs leave ≈ 30–150 of ≈ 1 900 rows elastic, nearly the same
//! rows from one SQP iteration to the next; from an empty elastic set each of those rows joins
//! with a full step and is dropped again when its multiplier reaches γ, many of them several
//! times (BENCHMARKS.md, "The elastic step QPs, eleventh session"). Without elastic rows in the
//! previous solve the start is the unconstrained minimiser −B⁻¹g, bit for bit as before.
//!
//! Multipliers w are "forces": at the optimum Bp + g = Σ_i w_i a_i, with w_i ≥ 0 at a lower
//! bound, ≤ 0 at an upper bound, free for an equality, |w_i| ≤ γ for soft rows, w_i = ±γ where
//! a soft row is left violated.
//!
//! Screening: the exact row values r_i are recomputed only at "refresh" points p_ref. Between
//! refreshes a row whose distance from its nearest violation at p_ref exceeds ‖a_i‖·‖p − p_ref‖
//! cannot be violated at p, so only the other rows are evaluated. A solve starts anchored at
//! p_ref = 0, where the row values are the given c_i (no dot product). A pass where screening
//! would check more than a quarter of the rows evaluates every row and re-anchors at p (a
//! refresh). The exact pass before the solution is accepted (after p is recomputed from the
//! working set) is screened the same way; its values and the refresh values of the rows it
//! rules out are the caller's linearised rows ([`DenseQp::values_at_solution`]).
//! Screening only skips rows that cannot be violated, so the rows chosen, the steps and the
//! solution do not depend on where the refreshes fall.

/// What a row is doing in the QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowState {
    /// Not active, multiplier 0: must satisfy l ≤ r ≤ u.
    Inactive,
    /// Active at its lower bound (also every active equality row).
    Lower,
    /// Active at its upper bound.
    Upper,
    /// A soft row left below its lower bound, multiplier +γ.
    ElasticLow,
    /// A soft row left above its upper bound, multiplier −γ.
    ElasticHigh,
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum QpOutcome {
    /// The optimum was found.
    Optimal,
    /// The hard rows cannot be met together.
    Infeasible,
    /// The iteration cap ran out.
    IterationLimit,
    /// B is not numerically positive definite (its Cholesky factorisation failed).
    NotPositiveDefinite,
    /// [`QpData::deadline`] passed before the optimum was found.
    TimeLimit,
    /// [`QpData::stop`] said to stop (the solve was cancelled from another thread).
    Stopped,
}

/// One QP's data. All matrices are dense row-major.
pub(crate) struct QpData<'a> {
    /// B (n × n), symmetric positive definite.
    pub hessian: &'a [f64],
    /// g (n).
    pub gradient: &'a [f64],
    /// Row normals a_i (rows × n).
    pub normals: &'a [f64],
    /// Row values at p = 0 (rows).
    pub values: &'a [f64],
    /// Row lower bounds (rows; −∞ for none).
    pub lower: &'a [f64],
    /// Row upper bounds (rows; +∞ for none).
    pub upper: &'a [f64],
    /// Rows that may be violated at the elastic cost (ignored without a weight).
    pub soft: &'a [bool],
    /// The elastic weight γ, or `None` for every row hard.
    pub weight: Option<f64>,
    /// Largest number of active-set changes.
    pub max_iterations: usize,
    /// The solve's time budget ends here (`None`: no budget). Checked every
    /// [`BUDGET_CHECK_CHANGES`] active-set changes, so that one QP of a very large problem
    /// (thousands of rows, hundreds of variables: minutes) cannot outlast it.
    pub deadline: Option<std::time::Instant>,
    /// Asked at the same times: true ends the QP with [`QpOutcome::Stopped`] (a cancelled
    /// solve); `None`: never.
    pub stop: Option<&'a dyn Fn() -> bool>,
}

/// Active-set changes between two looks at [`QpData::deadline`] and [`QpData::stop`] (the
/// first at the first change): a clock read costs ≈ 25 ns, a change at least n² operations.
pub const BUDGET_CHECK_CHANGES: usize = 64;

/// Relative size below which a new normal counts as dependent on the active ones.
const DEPENDENCE: f64 = 1e-15;
/// Least-squares multipliers: a normal whose part outside the span of the earlier active
/// normals is below this share of its length counts as dependent.
const LS_DEPENDENCE: f64 = 1e-10;
/// Row feasibility tolerance of the QP, relative to 1 + |bound|.
const ROW_TOLERANCE: f64 = 1e-10;
/// Working sets remembered for the cycle test: a working set (with its elastic rows) that
/// recurs at a row's joining fixes p and the multipliers, so the method is cycling; exact
/// arithmetic never repeats one (the dual objective rises at every full step).
const REMEMBERED_SETS: usize = 256;
/// Recurrences of one working set at which the solve gives up with
/// [`QpOutcome::IterationLimit`] (the end it would reach at the iteration cap).
const SET_RECURRENCES: usize = 3;

/// A 64-bit code of row `i` in state `s` (0 for inactive), summed by XOR into the working
/// set's fingerprint.
fn state_code(i: usize, s: RowState) -> u64 {
    let k = match s {
        RowState::Inactive => return 0,
        RowState::Lower => 1,
        RowState::Upper => 2,
        RowState::ElasticLow => 3,
        RowState::ElasticHigh => 4,
    };
    // splitmix64 finaliser.
    let mut z = (i as u64)
        .wrapping_mul(8)
        .wrapping_add(k)
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The QP workspace: every buffer is kept between solves (sizes only grow).
#[derive(Debug, Default, Clone)]
pub(crate) struct DenseQp {
    n: usize,
    rows: usize,
    /// Cholesky factor L of B, row-major lower triangle.
    chol: Vec<f64>,
    /// J = L⁻ᵀQ, column-major (column k contiguous).
    jmat: Vec<f64>,
    /// R, column-major upper triangle (column k of the active set contiguous).
    rmat: Vec<f64>,
    /// Active rows in factor order.
    active: Vec<usize>,
    /// Row states.
    pub state: Vec<RowState>,
    /// Row multipliers (forces), see the module docs.
    pub w: Vec<f64>,
    /// Row values at the reference point (exact there), or at p for checked rows.
    r: Vec<f64>,
    /// Rows to evaluate in a screened pass (ascending).
    pending: Vec<usize>,
    /// Their values at p.
    pending_r: Vec<f64>,
    /// Slack of each row at the reference point, min(r − l, u − r) in row units (for an
    /// elastic row its distance from returning inside its bounds, negative once inside); −∞
    /// when it must be checked. Row i can be violated at p only if slack_i ≤ ‖a_i‖·‖p − p_ref‖.
    slack: Vec<f64>,
    norms: Vec<f64>,
    /// The reference point of the screening (0 at the start of a solve).
    p_ref: Vec<f64>,
    /// Rows in an elastic state.
    elastic_rows: usize,
    /// The QP solution p (n).
    pub p: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// Rows active at the end of the previous solve, tried first (warm start).
    warm: Vec<usize>,
    /// Least-squares workspace: the active normals (n × q, column-major), then reflected.
    ls_a: Vec<f64>,
    /// Least-squares right-hand side (n).
    ls_b: Vec<f64>,
    /// Active-set changes in the last solve.
    pub iterations: usize,
    /// Full passes over the rows (refreshes) in the last solve.
    pub refreshes: usize,
    /// XOR of [`state_code`] over every row: the fingerprint of the working and elastic sets.
    fingerprint: u64,
    /// Fingerprints at the last [`REMEMBERED_SETS`] joinings (a ring).
    seen: Vec<u64>,
    /// Elastic rows (with their side) at the end of the previous optimal solve, the next
    /// solve's elastic start; cleared by [`DenseQp::set_warm_rows`] (a new SQP solve).
    carried: Vec<(usize, RowState)>,
}

/// A step: the row being added, the direction of its multiplier, its target bound.
#[derive(Clone, Copy)]
struct Candidate {
    row: usize,
    sigma: f64,
    target: f64,
    side: RowState,
}

impl DenseQp {
    /// Rows to try first in the next solve (e.g. from a previous solution's multipliers).
    /// Also forgets the previous solve's elastic rows: the next solve starts with none.
    pub fn set_warm_rows(&mut self, rows: impl IntoIterator<Item = usize>) {
        self.carried.clear();
        self.warm.clear();
        self.warm.extend(rows);
    }

    fn resize(&mut self, n: usize, rows: usize) {
        self.n = n;
        self.rows = rows;
        for v in [&mut self.chol, &mut self.jmat, &mut self.rmat] {
            v.clear();
            v.resize(n * n, 0.0);
        }
        for v in [
            &mut self.p,
            &mut self.d,
            &mut self.z,
            &mut self.rv,
            &mut self.p_ref,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in [&mut self.w, &mut self.r, &mut self.slack, &mut self.norms] {
            v.clear();
            v.resize(rows, 0.0);
        }
        self.state.clear();
        self.state.resize(rows, RowState::Inactive);
        self.elastic_rows = 0;
        self.active.clear();
    }

    /// Cholesky factor of B and J = L⁻ᵀ; false if B is not positive definite.
    fn factor(&mut self, b: &[f64]) -> bool {
        let n = self.n;
        let l = &mut self.chol;
        for i in 0..n {
            for j in 0..=i {
                let mut s = b[i * n + j];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return false;
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + j] = s / l[j * n + j];
                }
            }
        }
        // X = L⁻¹ (lower triangular, row-major); J = Xᵀ, so J column-major is X row-major.
        let x = &mut self.jmat;
        x.fill(0.0);
        for j in 0..n {
            x[j * n + j] = 1.0 / l[j * n + j];
            for i in j + 1..n {
                let mut s = 0.0;
                for k in j..i {
                    s -= l[i * n + k] * x[k * n + j];
                }
                x[i * n + j] = s / l[i * n + i];
            }
        }
        true
    }

    fn row_range(data: &QpData<'_>, i: usize) -> (f64, f64) {
        (data.lower[i], data.upper[i])
    }

    /// Multiplier range of a row active on `side`.
    fn range(data: &QpData<'_>, i: usize, side: RowState) -> (f64, f64) {
        let gamma = match data.weight {
            Some(g) if data.soft[i] => g,
            _ => f64::INFINITY,
        };
        let (l, u) = Self::row_range(data, i);
        match side {
            RowState::Lower if l == u => (-gamma, gamma),
            RowState::Lower => (0.0, gamma),
            _ => (-gamma, 0.0),
        }
    }

    /// The state a row on `side` takes when its multiplier reaches the high (or low) end.
    fn leave(data: &QpData<'_>, i: usize, side: RowState, at_high: bool) -> RowState {
        let (l, u) = Self::row_range(data, i);
        match (side, at_high) {
            (RowState::Lower, true) => RowState::ElasticLow,
            (RowState::Lower, false) if l == u => RowState::ElasticHigh,
            (RowState::Lower, false) => RowState::Inactive,
            (_, true) => RowState::Inactive,
            (_, false) => RowState::ElasticHigh,
        }
    }

    fn dot_row(data: &QpData<'_>, i: usize, v: &[f64]) -> f64 {
        let n = v.len();
        data.normals[i * n..(i + 1) * n]
            .iter()
            .zip(v)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// Screening anchored at p_ref = 0 at the start of a solve, where every row's value is its
    /// value c_i (a_i·0 is ±0, so c_i + a_i·0 is c_i up to the sign of a zero): the slacks
    /// cost no dot product, and where the solution p is short (the SQP's late iterations) the
    /// screened passes, the exact one included, check few rows. The working set is empty here;
    /// the carried elastic rows (the elastic start) are weighed by their distance from
    /// returning inside their bounds, every other row as inactive.
    fn anchor_at_zero(&mut self, data: &QpData<'_>) {
        let rows = self.rows;
        let (c, lower, upper) = (
            &data.values[..rows],
            &data.lower[..rows],
            &data.upper[..rows],
        );
        let out = &mut self.slack[..rows];
        for i in 0..rows {
            out[i] = (c[i] - lower[i]).min(upper[i] - c[i]);
        }
        if self.elastic_rows > 0 {
            for i in 0..rows {
                match self.state[i] {
                    RowState::ElasticLow => out[i] = lower[i] - c[i],
                    RowState::ElasticHigh => out[i] = c[i] - upper[i],
                    _ => {}
                }
            }
        }
        self.r[..rows].copy_from_slice(c);
        self.p_ref.fill(0.0);
    }

    /// Exact values of every row at p; slacks; p_ref = p. Returns the most
    /// violated row at p (as [`DenseQp::weigh`] over every row in ascending order would): a
    /// row can only be violated where its slack is negative, so only those rows are weighed.
    fn refresh(&mut self, data: &QpData<'_>) -> Option<(f64, Candidate)> {
        let (n, rows) = (self.n, self.rows);
        self.refreshes += 1;
        row_values(data.normals, n, data.values, &self.p, &mut self.r);
        // Every row as if inactive (no branch on the state), then the others: the active rows
        // (never violated) and the elastic ones (violated when back inside their bounds).
        let mut negative = false;
        {
            let (r, lower, upper) = (&self.r[..rows], &data.lower[..rows], &data.upper[..rows]);
            let out = &mut self.slack[..rows];
            for i in 0..rows {
                let slack = (r[i] - lower[i]).min(upper[i] - r[i]);
                negative |= slack < 0.0;
                out[i] = slack;
            }
        }
        if self.elastic_rows > 0 {
            for i in 0..rows {
                let slack = match self.state[i] {
                    RowState::ElasticLow => data.lower[i] - self.r[i],
                    RowState::ElasticHigh => self.r[i] - data.upper[i],
                    _ => continue,
                };
                negative |= slack < 0.0;
                self.slack[i] = slack;
            }
        }
        for &i in &self.active {
            self.slack[i] = f64::NEG_INFINITY;
        }
        // A violated row has a slack below −1e-10.
        let mut best = None;
        if negative {
            for i in 0..rows {
                if self.slack[i] < 0.0 {
                    self.weigh(data, i, self.r[i], &mut best);
                }
            }
        }
        self.p_ref[..n].copy_from_slice(&self.p[..n]);
        best
    }

    /// How far row i is violated at p (exact value `r`), and how to add it.
    fn violation(data: &QpData<'_>, i: usize, state: RowState, r: f64) -> Option<(f64, Candidate)> {
        let (l, u) = (data.lower[i], data.upper[i]);
        let tol = |b: f64| ROW_TOLERANCE * (1.0 + b.abs());
        let c = |sigma: f64, target: f64, side: RowState| Candidate {
            row: i,
            sigma,
            target,
            side,
        };
        match state {
            RowState::Inactive if l - r > tol(l) => Some((l - r, c(1.0, l, RowState::Lower))),
            RowState::Inactive if r - u > tol(u) => {
                let side = if l == u {
                    RowState::Lower
                } else {
                    RowState::Upper
                };
                Some((r - u, c(-1.0, u, side)))
            }
            RowState::ElasticLow if r - l > tol(l) => Some((r - l, c(-1.0, l, RowState::Lower))),
            RowState::ElasticHigh if u - r > tol(u) => {
                let side = if l == u {
                    RowState::Lower
                } else {
                    RowState::Upper
                };
                Some((u - r, c(1.0, u, side)))
            }
            _ => None,
        }
    }

    /// The most violated row (scaled by its normal), checking the warm rows first and then
    /// every row that screening cannot rule out. `exact`: the pass before acceptance, which
    /// when it finds no violated row leaves the caller's row values in `r` (see
    /// [`DenseQp::values_at_solution`]).
    ///
    /// A pass where screening would check more than a quarter of the rows is a refresh: it
    /// evaluates each row once and re-anchors the screening at p. Rows screening rules out
    /// cannot be violated, so the row chosen is the one the unscreened pass would choose.
    fn select(&mut self, data: &QpData<'_>, exact: bool) -> Option<Candidate> {
        let mut best: Option<(f64, Candidate)> = None;
        let warm = std::mem::take(&mut self.warm);
        for &i in &warm {
            if i < self.rows {
                self.consider(data, i, &mut best);
            }
        }
        self.warm = warm;
        if best.is_some() {
            return best.map(|b| b.1);
        }
        let delta = self
            .p
            .iter()
            .zip(&self.p_ref)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let margin = 1e-12 * (1.0 + delta);
        let reach = delta + margin;
        let rows = self.rows;
        // The rows in reach (with the working set, at −∞), listed without a branch: each index
        // is written and kept when in reach; eight rows at a time, skipped together when none
        // is in reach (most, in a screened pass). `pending` keeps its length (`rows`, no
        // clearing between passes): the list is its first `checked` entries.
        let mut pending = std::mem::take(&mut self.pending);
        if pending.len() != rows {
            pending.clear();
            pending.resize(rows, 0);
        }
        let mut checked = 0;
        let (slack, norms) = (&self.slack[..rows], &self.norms[..rows]);
        let (mut slack8, mut norms8) = (slack.chunks_exact(8), norms.chunks_exact(8));
        for (b, (d, a)) in (&mut slack8).zip(&mut norms8).enumerate() {
            let mut hit = [false; 8];
            let mut any = false;
            for j in 0..8 {
                hit[j] = d[j] <= a[j] * reach;
                any |= hit[j];
            }
            if any {
                for (j, h) in hit.into_iter().enumerate() {
                    pending[checked] = 8 * b + j;
                    checked += usize::from(h);
                }
            }
        }
        let whole = rows / 8 * 8;
        for (k, (&d, &a)) in slack8
            .remainder()
            .iter()
            .zip(norms8.remainder())
            .enumerate()
        {
            pending[checked] = whole + k;
            checked += usize::from(d <= a * reach);
        }
        if checked * 4 > rows {
            // Screening no longer pays: evaluate every row and re-anchor the slacks at p.
            self.pending = pending;
            return self.refresh(data).map(|b| b.1);
        }
        // Off the working set.
        let mut kept = 0;
        for k in 0..checked {
            let i = pending[k];
            pending[kept] = i;
            kept += usize::from(!matches!(self.state[i], RowState::Lower | RowState::Upper));
        }
        let list = &pending[..kept];
        // Eight rows at a time: eight independent sums hide the add latency (same bits). The
        // values are kept (in `r`) only by the exact pass, and only once it has found no
        // violated row. A row `r` holds otherwise is its value at p_ref (inside its bounds
        // when out of reach), or for a warm row its value at the p of the pass, which the
        // exact pass evaluates again first.
        let n = self.n;
        let mut values = std::mem::take(&mut self.pending_r);
        values.clear();
        let mut blocks = list.chunks_exact(8);
        for b in &mut blocks {
            let row = |i: usize| &data.normals[i * n..(i + 1) * n];
            let p = &self.p[..n];
            let sums = dot_rows(std::array::from_fn::<_, 8, _>(|j| row(b[j])), p);
            for (&i, s) in b.iter().zip(sums) {
                let r = data.values[i] + s;
                values.push(r);
                self.weigh(data, i, r, &mut best);
            }
        }
        for &i in blocks.remainder() {
            let r = data.values[i] + Self::dot_row(data, i, &self.p);
            values.push(r);
            self.weigh(data, i, r, &mut best);
        }
        if exact && best.is_none() {
            for (&i, &r) in list.iter().zip(&values) {
                self.r[i] = r;
            }
            // The working set and the elastic rows are outside the screening: their values at
            // p are the caller's too.
            for k in 0..self.active.len() {
                let i = self.active[k];
                self.r[i] = data.values[i] + Self::dot_row(data, i, &self.p);
            }
            if self.elastic_rows > 0 {
                for i in 0..rows {
                    if matches!(self.state[i], RowState::ElasticLow | RowState::ElasticHigh) {
                        self.r[i] = data.values[i] + Self::dot_row(data, i, &self.p);
                    }
                }
            }
        }
        self.pending = pending;
        self.pending_r = values;
        best.map(|b| b.1)
    }

    /// Evaluate row i at p and keep it in `best` if it is the most violated so far.
    fn consider(&mut self, data: &QpData<'_>, i: usize, best: &mut Option<(f64, Candidate)>) {
        let state = self.state[i];
        if matches!(state, RowState::Lower | RowState::Upper) {
            return;
        }
        let r = data.values[i] + Self::dot_row(data, i, &self.p);
        self.r[i] = r;
        self.weigh(data, i, r, best);
    }

    /// Keep row i (value `r` at p) in `best` if it is the most violated so far; active rows
    /// are skipped.
    fn weigh(&self, data: &QpData<'_>, i: usize, r: f64, best: &mut Option<(f64, Candidate)>) {
        let state = self.state[i];
        if matches!(state, RowState::Lower | RowState::Upper) {
            return;
        }
        if let Some((v, c)) = Self::violation(data, i, state, r) {
            let scaled = if self.norms[i] > 0.0 {
                v / self.norms[i]
            } else {
                v
            };
            if best.as_ref().is_none_or(|(b, _)| scaled > *b) {
                *best = Some((scaled, c));
            }
        }
    }

    /// Solve the QP. The solution is in `p`, `w` and `state`.
    pub fn solve(&mut self, data: &QpData<'_>) -> QpOutcome {
        let n = data.gradient.len();
        let rows = data.values.len();
        self.resize(n, rows);
        self.iterations = 0;
        self.refreshes = 0;
        self.fingerprint = 0;
        self.seen.clear();
        if !self.factor(data.hessian) {
            return QpOutcome::NotPositiveDefinite;
        }
        row_norms(data.normals, n, &mut self.norms[..rows]);
        // The carried elastic rows start at their multipliers ±γ (see the module docs); z is
        // the gradient ĝ = g − Σ_E w_i a_i of the start, g itself when nothing is carried.
        let carried = std::mem::take(&mut self.carried);
        self.z.copy_from_slice(data.gradient);
        if let Some(gamma) = data.weight {
            for &(i, s) in &carried {
                if i < rows && data.soft[i] {
                    let w = if s == RowState::ElasticLow {
                        gamma
                    } else {
                        -gamma
                    };
                    self.w[i] = w;
                    self.set_state(i, s);
                    for (z, a) in self.z.iter_mut().zip(&data.normals[i * n..(i + 1) * n]) {
                        *z -= w * a;
                    }
                }
            }
        }
        self.carried = carried;
        // p = −J Jᵀ ĝ.
        self.p.fill(0.0);
        for k in 0..n {
            let col = &self.jmat[k * n..(k + 1) * n];
            let s: f64 = col.iter().zip(&self.z).map(|(a, b)| a * b).sum();
            for (p, c) in self.p.iter_mut().zip(col) {
                *p -= s * c;
            }
        }
        // No first refresh: the screening starts from p = 0, and a pass that would check more
        // than a quarter of the rows refreshes at p (after the warm rows have been tried).
        self.anchor_at_zero(data);
        let mut exact_pass = false;
        loop {
            let Some(cand) = self.select(data, exact_pass) else {
                if exact_pass {
                    break;
                }
                // Recompute p and the active multipliers from the final working set (the
                // steps accumulate rounding), then check every row exactly.
                self.polish(data);
                exact_pass = true;
                continue;
            };
            exact_pass = false;
            match self.add(data, cand) {
                Ok(()) => {}
                Err(outcome) => {
                    self.finish_warm();
                    return outcome;
                }
            }
        }
        self.finish_warm();
        // The elastic rows for the next solve's start (none to look for without elastic rows,
        // as in every hard QP).
        self.carried.clear();
        if self.elastic_rows > 0 {
            for i in 0..rows {
                if matches!(self.state[i], RowState::ElasticLow | RowState::ElasticHigh) {
                    self.carried.push((i, self.state[i]));
                }
            }
        }
        QpOutcome::Optimal
    }

    /// p and the active multipliers from the working set: with p = Ju, u₁ = R⁻ᵀb (b the
    /// active rows' targets minus their values) and u₂ = −(Jᵀĝ)₂, w_A = R⁻¹(u₁ + (Jᵀĝ)₁), where
    /// ĝ = g − Σ_elastic w_i a_i.
    fn polish(&mut self, data: &QpData<'_>) {
        let n = self.n;
        let q = self.active.len();
        // ĝ into z.
        self.z.copy_from_slice(data.gradient);
        for i in 0..self.rows {
            if matches!(self.state[i], RowState::ElasticLow | RowState::ElasticHigh) {
                let w = self.w[i];
                for (z, a) in self.z.iter_mut().zip(&data.normals[i * n..(i + 1) * n]) {
                    *z -= w * a;
                }
            }
        }
        // d = Jᵀĝ.
        for k in 0..n {
            let col = &self.jmat[k * n..(k + 1) * n];
            self.d[k] = col.iter().zip(&self.z).map(|(x, y)| x * y).sum();
        }
        // u₁ = R⁻ᵀb by forward substitution (Rᵀ is lower triangular), into rv.
        for k in 0..q {
            let row = self.active[k];
            let target = if self.state[row] == RowState::Upper {
                data.upper[row]
            } else {
                data.lower[row]
            };
            let mut s = target - data.values[row];
            for ii in 0..k {
                s -= self.rmat[k * n + ii] * self.rv[ii];
            }
            self.rv[k] = s / self.rmat[k * n + k];
        }
        // p = J₁u₁ − J₂(Jᵀĝ)₂.
        self.p.fill(0.0);
        for k in 0..n {
            let u = if k < q { self.rv[k] } else { -self.d[k] };
            let col = &self.jmat[k * n..(k + 1) * n];
            for (p, c) in self.p.iter_mut().zip(col) {
                *p += u * c;
            }
        }
        // w_A = R⁻¹(u₁ + (Jᵀĝ)₁), back substitution; z reused as the right-hand side.
        for k in 0..q {
            self.z[k] = self.rv[k] + self.d[k];
        }
        for ii in (0..q).rev() {
            let mut s = self.z[ii];
            for k in ii + 1..q {
                s -= self.rmat[k * n + ii] * self.z[k];
            }
            self.z[ii] = s / self.rmat[ii * n + ii];
        }
        for k in 0..q {
            self.w[self.active[k]] = self.z[k];
        }
    }

    /// The row values at the solution p of the last [`DenseQp::solve`] that returned
    /// [`QpOutcome::Optimal`], for every row: c_i + a_iᵀp with the bits of [`row_values`] at p
    /// for each row the exact pass had to evaluate (the rows screening could not rule out,
    /// the working set and the elastic rows); every other row is strictly inside its bounds at
    /// p and holds its exact value at the last refresh point (or c_i), also strictly inside.
    /// So each row's violation max(l − r, r − u, 0) and every test of a bound against `ftol` > 0
    /// are those of the exact values.
    pub fn values_at_solution(&self) -> &[f64] {
        &self.r[..self.rows]
    }

    /// Least-squares forces on the final working set: the w_A minimising ‖Σ_A w_i a_i − g‖₂
    /// (Householder QR of the active normals), written into `forces` for every row (0 off the
    /// working set), each clipped to its sign range (≥ 0 at a lower bound, ≤ 0 at an upper
    /// bound, free for an equality). Unlike the QP's own multipliers these do not carry the
    /// step's term Bp, so where B is poor (a BFGS matrix after a gradient jump) they still show
    /// a stationary point as one. False, with `forces` untouched, when the working set holds an
    /// elastic row or its normals are numerically dependent; the caller then keeps the QP's.
    pub fn least_squares_forces(&mut self, data: &QpData<'_>, forces: &mut [f64]) -> bool {
        let n = self.n;
        let q = self.active.len();
        if self
            .state
            .iter()
            .any(|s| matches!(s, RowState::ElasticLow | RowState::ElasticHigh))
        {
            return false;
        }
        self.ls_a.clear();
        for &row in &self.active {
            self.ls_a
                .extend_from_slice(&data.normals[row * n..(row + 1) * n]);
        }
        self.ls_b.clear();
        self.ls_b.extend_from_slice(data.gradient);
        let (a, b) = (&mut self.ls_a, &mut self.ls_b);
        for k in 0..q {
            // Householder reflection of column k below the diagonal.
            let col = &mut a[k * n..(k + 1) * n];
            let norm = col[k..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= LS_DEPENDENCE * self.norms[self.active[k]] {
                return false;
            }
            let alpha = if col[k] > 0.0 { -norm } else { norm };
            col[k] -= alpha;
            let vnorm2 = col[k..].iter().map(|v| v * v).sum::<f64>();
            let (head, tail) = a.split_at_mut((k + 1) * n);
            let v = &head[k * n + k..(k + 1) * n];
            for j in 0..q - k - 1 {
                let c = &mut tail[j * n + k..(j + 1) * n];
                let s = 2.0 * v.iter().zip(c.iter()).map(|(x, y)| x * y).sum::<f64>() / vnorm2;
                for (cj, vj) in c.iter_mut().zip(v) {
                    *cj -= s * vj;
                }
            }
            let s = 2.0 * v.iter().zip(&b[k..]).map(|(x, y)| x * y).sum::<f64>() / vnorm2;
            for (bj, vj) in b[k..].iter_mut().zip(v) {
                *bj -= s * vj;
            }
            // R's diagonal entry.
            head[k * n + k] = alpha;
        }
        // Back substitution R w = (Qᵀg)₁ (R above the diagonal of the reflected columns).
        for k in (0..q).rev() {
            let mut s = b[k];
            for j in k + 1..q {
                s -= a[j * n + k] * b[j];
            }
            b[k] = s / a[k * n + k];
        }
        forces.fill(0.0);
        for (k, &row) in self.active.iter().enumerate() {
            let (lo, hi) = Self::range(data, row, self.state[row]);
            forces[row] = b[k].clamp(lo, hi);
        }
        true
    }

    fn finish_warm(&mut self) {
        self.warm.clear();
        self.warm.extend_from_slice(&self.active);
    }

    /// Bring row `cand.row` to its target (or its multiplier to a bound), dropping active rows
    /// whose multipliers reach a bound on the way.
    fn add(&mut self, data: &QpData<'_>, cand: Candidate) -> Result<(), QpOutcome> {
        let n = self.n;
        let i = cand.row;
        let sigma = cand.sigma;
        let (lo_q, hi_q) = Self::range(data, i, cand.side);
        loop {
            self.iterations += 1;
            if self.iterations > data.max_iterations {
                return Err(QpOutcome::IterationLimit);
            }
            if (self.iterations - 1).is_multiple_of(BUDGET_CHECK_CHANGES) {
                if data.stop.is_some_and(|stop| stop()) {
                    return Err(QpOutcome::Stopped);
                }
                if data
                    .deadline
                    .is_some_and(|d| std::time::Instant::now() >= d)
                {
                    return Err(QpOutcome::TimeLimit);
                }
            }
            let q = self.active.len();
            let a = &data.normals[i * n..(i + 1) * n];
            // d = Jᵀa.
            for k in 0..n {
                let col = &self.jmat[k * n..(k + 1) * n];
                self.d[k] = col.iter().zip(a).map(|(x, y)| x * y).sum();
            }
            let dd: f64 = self.d.iter().map(|v| v * v).sum();
            let zz: f64 = self.d[q..].iter().map(|v| v * v).sum();
            let dependent = zz <= DEPENDENCE * dd;
            // z = J₂ d₂.
            self.z.fill(0.0);
            if !dependent {
                for k in q..n {
                    let dk = self.d[k];
                    let col = &self.jmat[k * n..(k + 1) * n];
                    for (z, c) in self.z.iter_mut().zip(col) {
                        *z += dk * c;
                    }
                }
            }
            // rv = R⁻¹ d₁.
            for ii in (0..q).rev() {
                let mut s = self.d[ii];
                for k in ii + 1..q {
                    s -= self.rmat[k * n + ii] * self.rv[k];
                }
                self.rv[ii] = s / self.rmat[ii * n + ii];
            }
            // Full step.
            let r_now = data.values[i] + Self::dot_row(data, i, &self.p);
            let gap = (sigma * (cand.target - r_now)).max(0.0);
            let t2 = if dependent { f64::INFINITY } else { gap / zz };
            // Dual limits of the active rows: dw_k = −σ·rv_k per unit step.
            let mut t1 = f64::INFINITY;
            let mut drop: Option<(usize, bool)> = None;
            for k in 0..q {
                let row = self.active[k];
                let dw = -sigma * self.rv[k];
                let (lo, hi) = Self::range(data, row, self.state[row]);
                let wk = self.w[row];
                let (lim, high) = if dw > 0.0 {
                    ((hi - wk).max(0.0) / dw, true)
                } else if dw < 0.0 {
                    ((wk - lo).max(0.0) / -dw, false)
                } else {
                    continue;
                };
                if lim < t1 {
                    t1 = lim;
                    drop = Some((k, high));
                }
            }
            let w0 = self.w[i];
            let tq = if sigma > 0.0 { hi_q - w0 } else { w0 - lo_q }.max(0.0);
            let t = t1.min(t2).min(tq);
            if !t.is_finite() {
                return Err(QpOutcome::Infeasible);
            }
            // Step.
            for k in 0..q {
                let row = self.active[k];
                self.w[row] -= sigma * t * self.rv[k];
            }
            self.w[i] = w0 + sigma * t;
            if !dependent && t > 0.0 {
                for (p, z) in self.p.iter_mut().zip(&self.z) {
                    *p += sigma * t * z;
                }
            }
            if t == t2 && t2 <= tq {
                // Row i joins the active set.
                self.append(i);
                self.set_state(i, cand.side);
                let fp = self.fingerprint;
                if self.seen.iter().filter(|&&s| s == fp).count() + 1 >= SET_RECURRENCES {
                    return Err(QpOutcome::IterationLimit);
                }
                if self.seen.len() < REMEMBERED_SETS {
                    self.seen.push(fp);
                } else {
                    self.seen[self.iterations % REMEMBERED_SETS] = fp;
                }
                self.slack[i] = f64::NEG_INFINITY;
                return Ok(());
            }
            if t == tq {
                // Its multiplier reached a bound before the row did.
                let high = sigma > 0.0;
                self.w[i] = if high { hi_q } else { lo_q };
                self.set_state(i, Self::leave(data, i, cand.side, high));
                self.slack[i] = f64::NEG_INFINITY;
                return Ok(());
            }
            let (k, high) = drop.expect("a finite dual limit names its row");
            let row = self.active[k];
            let side = self.state[row];
            let (lo, hi) = Self::range(data, row, side);
            self.w[row] = if high { hi } else { lo };
            if self.w[row] == 0.0 {
                self.w[row] = 0.0;
            }
            self.set_state(row, Self::leave(data, row, side, high));
            self.slack[row] = f64::NEG_INFINITY;
            self.remove(k);
        }
    }

    /// Set row i's state, keeping the fingerprint.
    fn set_state(&mut self, i: usize, s: RowState) {
        let elastic = |s: RowState| matches!(s, RowState::ElasticLow | RowState::ElasticHigh);
        self.elastic_rows =
            self.elastic_rows + usize::from(elastic(s)) - usize::from(elastic(self.state[i]));
        self.fingerprint ^= state_code(i, self.state[i]) ^ state_code(i, s);
        self.state[i] = s;
    }

    /// Append the row whose d = Jᵀa is in `d` to the factorisation.
    fn append(&mut self, row: usize) {
        let n = self.n;
        let q = self.active.len();
        for j in (q + 1..n).rev() {
            let (a, b) = (self.d[j - 1], self.d[j]);
            if b == 0.0 {
                continue;
            }
            let h = givens_norm(a, b);
            let (c, s) = (a / h, b / h);
            self.d[j - 1] = h;
            self.d[j] = 0.0;
            rotate_columns(&mut self.jmat, n, j - 1, j, c, s);
        }
        for ii in 0..=q {
            self.rmat[q * n + ii] = self.d[ii];
        }
        self.active.push(row);
    }

    /// Remove active position k from the factorisation.
    fn remove(&mut self, k: usize) {
        let n = self.n;
        let q = self.active.len();
        for col in k..q - 1 {
            for ii in 0..=col + 1 {
                self.rmat[col * n + ii] = self.rmat[(col + 1) * n + ii];
            }
        }
        for ii in 0..n {
            self.rmat[(q - 1) * n + ii] = 0.0;
        }
        self.active.remove(k);
        let q = q - 1;
        for j in k..q {
            let (a, b) = (self.rmat[j * n + j], self.rmat[j * n + j + 1]);
            if b == 0.0 {
                continue;
            }
            let h = givens_norm(a, b);
            let (c, s) = (a / h, b / h);
            for col in j..q {
                let (x, y) = (self.rmat[col * n + j], self.rmat[col * n + j + 1]);
                self.rmat[col * n + j] = c * x + s * y;
                self.rmat[col * n + j + 1] = -s * x + c * y;
            }
            self.rmat[j * n + j + 1] = 0.0;
            rotate_columns(&mut self.jmat, n, j, j + 1, c, s);
        }
    }
}

/// `out_i = values_i + a_i·p` for the first `out.len()` rows of the row-major normals (n
/// per row), eight rows at a time. Each row is summed in index order from −0.0, exactly as
/// `values_i + a_i.iter().zip(p).map(|(a, b)| a * b).sum()` (the same bits); the eight
/// independent sums hide the latency of the additions.
pub(crate) fn row_values(normals: &[f64], n: usize, values: &[f64], p: &[f64], out: &mut [f64]) {
    let count = out.len().min(values.len());
    let p = &p[..n];
    let mut blocks = normals[..count * n].chunks_exact(8 * n);
    let mut outs = out[..count].chunks_exact_mut(8);
    let mut vals = values[..count].chunks_exact(8);
    for ((b, o), v) in (&mut blocks).zip(&mut outs).zip(&mut vals) {
        let s = dot_rows(block_rows(b, n), p);
        for j in 0..8 {
            o[j] = v[j] + s[j];
        }
    }
    let rest = blocks.remainder().chunks_exact(n);
    for ((a, o), &v) in rest.zip(outs.into_remainder()).zip(vals.remainder()) {
        *o = v + a.iter().zip(p).map(|(x, y)| x * y).sum::<f64>();
    }
}

/// `out_i = ‖a_i‖` for the first `out.len()` rows of the row-major normals (n per row), eight
/// rows at a time; each square sum in index order from −0.0 (the bits of
/// `a_i.iter().map(|v| v * v).sum::<f64>().sqrt()`).
fn row_norms(normals: &[f64], n: usize, out: &mut [f64]) {
    let count = out.len();
    let mut blocks = normals[..count * n].chunks_exact(8 * n);
    let mut outs = out.chunks_exact_mut(8);
    for (b, o) in (&mut blocks).zip(&mut outs) {
        let s = square_sums(block_rows(b, n), n);
        for j in 0..8 {
            o[j] = s[j].sqrt();
        }
    }
    let rest = blocks.remainder().chunks_exact(n);
    for (a, o) in rest.zip(outs.into_remainder()) {
        *o = a.iter().map(|v| v * v).sum::<f64>().sqrt();
    }
}

/// The K dot products `r_j · p` (each row of r at least n = `p.len()` long), each summed in
/// index order from −0.0 (the bits of `iter().zip().map().sum()`), interleaved: K independent
/// sums hide the latency of the additions.
#[inline(always)]
fn dot_rows<const K: usize>(r: [&[f64]; K], p: &[f64]) -> [f64; K] {
    let n = p.len();
    let r: [&[f64]; K] = std::array::from_fn(|j| &r[j][..n]);
    let mut s = [-0.0_f64; K];
    for k in 0..n {
        let pk = p[k];
        for j in 0..K {
            s[j] += r[j][k] * pk;
        }
    }
    s
}

/// The K square sums `r_j · r_j` (first n entries of each row), as [`dot_rows`].
#[inline(always)]
#[allow(clippy::needless_range_loop)] // k walks the K rows together: the sums interleave
fn square_sums<const K: usize>(r: [&[f64]; K], n: usize) -> [f64; K] {
    let r: [&[f64]; K] = std::array::from_fn(|j| &r[j][..n]);
    let mut s = [-0.0_f64; K];
    for k in 0..n {
        for j in 0..K {
            s[j] += r[j][k] * r[j][k];
        }
    }
    s
}

/// The rows of a block of eight consecutive rows (8·n entries, row-major).
#[inline(always)]
fn block_rows(block: &[f64], n: usize) -> [&[f64]; 8] {
    std::array::from_fn(|j| &block[j * n..(j + 1) * n])
}

/// √(a² + b²), the length a Givens rotation of (a, b) leaves: the plain formula (≈ 2 % of a
/// certified search's CPU less than `f64::hypot`, measured on the study; z* moved by at most
/// 0.0071 on 619 tasks, BENCHMARKS.md), and `hypot` where the squares would overflow or
/// underflow (outside ≈ 1e-150…1e150), which the plain formula gets wrong.
fn givens_norm(a: f64, b: f64) -> f64 {
    let h = (a * a + b * b).sqrt();
    if (1e-150..=1e150).contains(&h) {
        h
    } else {
        a.hypot(b)
    }
}

/// Columns (i, j) of a column-major n × n matrix ← (c·Cᵢ + s·Cⱼ, −s·Cᵢ + c·Cⱼ).
fn rotate_columns(m: &mut [f64], n: usize, i: usize, j: usize, c: f64, s: f64) {
    let (lo, hi) = m.split_at_mut(j * n);
    let ci = &mut lo[i * n..(i + 1) * n];
    let cj = &mut hi[..n];
    for (x, y) in ci.iter_mut().zip(cj.iter_mut()) {
        let (a, b) = (*x, *y);
        *x = c * a + s * b;
        *y = -s * a + c * b;
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_givens_norm_is_hypot_within_an_ulp_and_exact_at_the_extremes() {
        for (a, b) in [(3.0, 4.0), (1e-3, -2.5), (-7.25, 1e-9), (0.5, 0.5)] {
            let (h, r) = (super::givens_norm(a, b), f64::hypot(a, b));
            assert!((h - r).abs() <= 2.0 * f64::EPSILON * r, "{a} {b}: {h} {r}");
        }
        // Squares that underflow or overflow: hypot's answer, not 0 or infinity.
        for (a, b) in [
            (3e-170, 4e-170),
            (1e-200, 0.0),
            (3e200, -4e200),
            (-1e300, 1e300),
        ] {
            assert_eq!(super::givens_norm(a, b), f64::hypot(a, b), "{a} {b}");
        }
        assert_eq!(super::givens_norm(0.0, 0.0), 0.0);
    }

    use super::*;

    /// A fixed pseudo-random sequence in [−1, 1) (xorshift64 from `seed`), for the many-row tests.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn qp(
        b: &[f64],
        g: &[f64],
        a: &[f64],
        c: &[f64],
        l: &[f64],
        u: &[f64],
        weight: Option<f64>,
    ) -> (QpOutcome, DenseQp) {
        let soft = vec![true; c.len()];
        let data = QpData {
            hessian: b,
            gradient: g,
            normals: a,
            values: c,
            lower: l,
            upper: u,
            soft: &soft,
            weight,
            max_iterations: 100,
            deadline: None,
            stop: None,
        };
        let mut w = DenseQp::default();
        let out = w.solve(&data);
        (out, w)
    }

    #[test]
    fn a_passed_deadline_or_a_stop_ends_the_qp_and_a_future_deadline_changes_nothing() {
        // min ½|p|² + (1, 0)·p with p₀ ≥ 1: one change brings the row to its bound.
        let (b, g, a, c, l, u) = (
            [1.0, 0.0, 0.0, 1.0],
            [1.0, 0.0],
            [1.0, 0.0],
            [0.0],
            [1.0],
            [f64::INFINITY],
        );
        let soft = [false];
        let base = QpData {
            hessian: &b,
            gradient: &g,
            normals: &a,
            values: &c,
            lower: &l,
            upper: &u,
            soft: &soft,
            weight: None,
            max_iterations: 100,
            deadline: None,
            stop: None,
        };
        let solve = |data: &QpData<'_>| {
            let mut w = DenseQp::default();
            let out = w.solve(data);
            (out, w.p.clone())
        };
        let (plain, p) = solve(&base);
        assert_eq!(plain, QpOutcome::Optimal);
        assert_eq!(p, vec![1.0, 0.0]);
        let now = std::time::Instant::now();
        let past = now
            .checked_sub(std::time::Duration::from_secs(1))
            .unwrap_or(now);
        let late = QpData {
            deadline: Some(past),
            ..base
        };
        assert_eq!(solve(&late).0, QpOutcome::TimeLimit);
        let stop = || true;
        let stopped = QpData {
            stop: Some(&stop),
            ..base
        };
        assert_eq!(solve(&stopped).0, QpOutcome::Stopped);
        let go_on = || false;
        let future = QpData {
            deadline: Some(now + std::time::Duration::from_secs(3600)),
            stop: Some(&go_on),
            ..base
        };
        assert_eq!(solve(&future), (QpOutcome::Optimal, p));
    }

    #[test]
    fn row_values_have_the_bits_of_the_iterator_sum() {
        // 11 rows of 5 (one block of eight and a remainder), with signed zeros and mixed
        // scales.
        let (n, count) = (5, 11);
        let normals: Vec<f64> = (0..n * count)
            .map(|k| match k % 7 {
                0 => -0.0,
                1 => 0.0,
                _ => ((k * 37 % 11) as f64 - 5.3) * 10f64.powi(k as i32 % 5 - 2),
            })
            .collect();
        let values = [
            -0.0, 0.0, 1e-17, -3.0, 2.5e8, -1.0, 0.1, 4.0, -0.0, 7e-3, 1e12,
        ];
        for p in [[0.3, -1e-9, 7.0, -0.0, 2.0], [-0.0; 5], [0.0; 5]] {
            let mut out = [f64::NAN; 11];
            row_values(&normals, n, &values, &p, &mut out);
            for i in 0..count {
                let a = &normals[i * n..(i + 1) * n];
                let want = values[i] + a.iter().zip(&p).map(|(x, y)| x * y).sum::<f64>();
                assert_eq!(out[i].to_bits(), want.to_bits(), "row {i}, p {p:?}");
            }
        }
        let mut norms = [f64::NAN; 11];
        row_norms(&normals, n, &mut norms);
        for i in 0..count {
            let a = &normals[i * n..(i + 1) * n];
            let want = a.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert_eq!(norms[i].to_bits(), want.to_bits(), "norm {i}");
        }
        let rows: Vec<&[f64]> = normals.chunks_exact(n).collect();
        let a = [rows[0], rows[2], rows[4], rows[6]];
        for (s, r) in square_sums(a, n).iter().zip(a) {
            assert_eq!(s.to_bits(), r.iter().map(|v| v * v).sum::<f64>().to_bits());
        }
        for (s, r) in dot_rows(a, rows[3]).iter().zip(a) {
            let want = r.iter().zip(rows[3]).map(|(x, y)| x * y).sum::<f64>();
            assert_eq!(s.to_bits(), want.to_bits());
        }
    }

    #[test]
    fn many_rows_screened_solve_is_feasible_stationary_and_reports_its_row_values() {
        // 6 variables, 300 two-sided rows from a fixed pseudo-random sequence, a few of them
        // binding (p = 0 is feasible, the gradient pushes out); solved cold, then again warm
        // from the first working set.
        let (n, rows) = (6, 300);
        let mut next = uniform(0x2545_F491_4F6C_DD1D_u64);
        let normals: Vec<f64> = (0..rows * n).map(|_| next()).collect();
        let values: Vec<f64> = (0..rows).map(|_| 0.1 * next()).collect();
        let lower: Vec<f64> = (0..rows).map(|_| -1.0 - next().abs()).collect();
        let upper: Vec<f64> = (0..rows).map(|_| 0.2 + next().abs()).collect();
        let mut b = vec![0.0; n * n];
        for j in 0..n {
            b[j * n + j] = 1.0 + j as f64 * 0.1;
        }
        let g: Vec<f64> = (0..n).map(|j| 5.0 * (j as f64 - 2.5)).collect();
        let soft = vec![false; rows];
        let data = QpData {
            hessian: &b,
            gradient: &g,
            normals: &normals,
            values: &values,
            lower: &lower,
            upper: &upper,
            soft: &soft,
            weight: None,
            max_iterations: 1000,
            deadline: None,
            stop: None,
        };
        let mut w = DenseQp::default();
        let mut first: Option<Vec<f64>> = None;
        for _ in 0..2 {
            assert_eq!(w.solve(&data), QpOutcome::Optimal);
            let mut want = vec![f64::NAN; rows];
            row_values(&normals, n, &values, &w.p, &mut want);
            let got = w.values_at_solution();
            assert_eq!(got.len(), rows);
            let (mut active, mut ruled_out) = (0, 0);
            for i in 0..rows {
                // Exact, or (a row the exact pass ruled out) strictly inside the bounds like
                // the exact value, off the working set.
                if got[i].to_bits() != want[i].to_bits() {
                    ruled_out += 1;
                    assert_eq!(w.state[i], RowState::Inactive, "row {i}");
                    assert!(got[i] > lower[i] && got[i] < upper[i], "row {i}");
                    assert!(want[i] > lower[i] && want[i] < upper[i], "row {i}");
                }
                assert!(
                    want[i] >= lower[i] - 1e-9 && want[i] <= upper[i] + 1e-9,
                    "row {i}"
                );
                if w.w[i] != 0.0 {
                    active += 1;
                    assert_eq!(got[i].to_bits(), want[i].to_bits(), "active row {i}");
                }
            }
            assert!(
                active >= 2,
                "only {active} rows bind: the test needs a working set"
            );
            // The warm solve ends with a screened exact pass (few rows in reach of p).
            assert!(
                first.is_none() || ruled_out > 0,
                "no row ruled out: the screened exact pass is not exercised"
            );
            // Bp + g = Σ w_i a_i.
            for j in 0..n {
                let bp: f64 = (0..n).map(|k| b[j * n + k] * w.p[k]).sum();
                let aw: f64 = (0..rows).map(|i| w.w[i] * normals[i * n + j]).sum();
                assert!((bp + g[j] - aw).abs() < 1e-9, "stationarity {j}");
            }
            match &first {
                None => first = Some(w.p.clone()),
                Some(p0) => {
                    for (a, b) in p0.iter().zip(&w.p) {
                        assert!((a - b).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn the_next_solve_starts_from_the_elastic_rows_and_reaches_the_same_solution_in_fewer_changes()
    {
        // 6 variables, 300 soft rows with narrow ranges scattered around p = 0, so that no p
        // meets them all: the solution leaves many rows elastic. A second solve on the same
        // workspace starts with those rows at ±γ (the SQP's next step QP, whose elastic set is
        // nearly the previous one): fewer active-set changes, the same p (the objective is
        // strictly convex). Then a moved QP (other values) from the carried set against a
        // fresh workspace, where some carried rows are wrong and are re-added: the same p.
        let (n, rows) = (6, 300);
        let mut next = uniform(0x0DDB_1A5E_5BAD_5EED_u64);
        let normals: Vec<f64> = (0..rows * n).map(|_| next()).collect();
        let values: Vec<f64> = (0..rows).map(|_| next()).collect();
        let lower: Vec<f64> = (0..rows).map(|_| 0.5 * next()).collect();
        let upper: Vec<f64> = lower.iter().map(|l| l + 0.8).collect();
        let mut b = vec![0.0; n * n];
        for j in 0..n {
            b[j * n + j] = 1.0 + j as f64 * 0.1;
        }
        let g: Vec<f64> = (0..n).map(|j| j as f64 - 2.5).collect();
        let soft = vec![true; rows];
        macro_rules! data {
            ($values:expr) => {
                QpData {
                    hessian: &b,
                    gradient: &g,
                    normals: &normals,
                    values: $values,
                    lower: &lower,
                    upper: &upper,
                    soft: &soft,
                    weight: Some(10.0),
                    max_iterations: 3000,
                    deadline: None,
                    stop: None,
                }
            };
        }
        let elastic = |w: &DenseQp| {
            w.state
                .iter()
                .filter(|s| matches!(s, RowState::ElasticLow | RowState::ElasticHigh))
                .count()
        };
        let same_p = |a: &DenseQp, b: &DenseQp| {
            for (x, y) in a.p.iter().zip(&b.p) {
                assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "p {x} vs {y}");
            }
        };
        let mut cold = DenseQp::default();
        assert_eq!(cold.solve(&data!(&values)), QpOutcome::Optimal);
        let (cold_changes, cold_elastic) = (cold.iterations, elastic(&cold));
        assert!(
            cold_elastic >= 50,
            "{cold_elastic} rows elastic: not elastic-heavy"
        );
        let mut warm = cold.clone();
        assert_eq!(warm.solve(&data!(&values)), QpOutcome::Optimal);
        assert_eq!(elastic(&warm), cold_elastic);
        assert!(
            warm.iterations * 2 < cold_changes,
            "{} changes carried against {cold_changes} cold",
            warm.iterations
        );
        same_p(&cold, &warm);
        // Forgetting the carried rows (a new SQP solve) gives the cold path again.
        let mut again = cold.clone();
        again.set_warm_rows(std::iter::empty());
        assert_eq!(again.solve(&data!(&values)), QpOutcome::Optimal);
        assert_eq!(again.iterations, cold_changes);
        // A moved QP from the carried set.
        let moved: Vec<f64> = values.iter().map(|v| v + 0.2 * next()).collect();
        let mut fresh = DenseQp::default();
        assert_eq!(fresh.solve(&data!(&moved)), QpOutcome::Optimal);
        assert_eq!(warm.solve(&data!(&moved)), QpOutcome::Optimal);
        same_p(&fresh, &warm);
    }

    #[test]
    fn a_short_step_is_solved_without_a_full_pass_over_the_rows() {
        // 6 variables, 400 rows c_i + a_iᵀp in [l_i, u_i] with p = 0 well inside (slack ≥ 0.2)
        // but three rows close to their upper bound, which a gradient along −a bends into:
        // the screening anchored at p = 0 sees the few rows in reach, no pass evaluates all.
        let (n, rows) = (6, 400);
        let mut next = uniform(0x9E37_79B9_7F4A_7C15_u64);
        let normals: Vec<f64> = (0..rows * n).map(|_| next()).collect();
        let mut values: Vec<f64> = (0..rows).map(|_| 0.1 * next()).collect();
        let lower: Vec<f64> = (0..rows).map(|_| -3.0 - next().abs()).collect();
        let upper: Vec<f64> = (0..rows).map(|_| 3.0 + next().abs()).collect();
        // Rows 7, 123 and 301 start 0.01 below their upper bounds.
        for i in [7, 123, 301] {
            values[i] = upper[i] - 0.01;
        }
        let b: Vec<f64> = (0..n * n)
            .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
            .collect();
        // g = −Σ of the three normals, scaled: the unconstrained step pushes them out.
        let g: Vec<f64> = (0..n)
            .map(|j| {
                -0.05
                    * [7, 123, 301]
                        .iter()
                        .map(|&i| normals[i * n + j])
                        .sum::<f64>()
            })
            .collect();
        let soft = vec![false; rows];
        let data = QpData {
            hessian: &b,
            gradient: &g,
            normals: &normals,
            values: &values,
            lower: &lower,
            upper: &upper,
            soft: &soft,
            weight: None,
            max_iterations: 1000,
            deadline: None,
            stop: None,
        };
        let mut w = DenseQp::default();
        assert_eq!(w.solve(&data), QpOutcome::Optimal);
        assert_eq!(w.refreshes, 0, "a full pass was made");
        let mut want = vec![f64::NAN; rows];
        row_values(&normals, n, &values, &w.p, &mut want);
        let got = w.values_at_solution();
        let mut active = 0;
        for i in 0..rows {
            assert!(
                want[i] >= lower[i] - 1e-10 && want[i] <= upper[i] + 1e-10,
                "row {i}"
            );
            if w.state[i] != RowState::Inactive {
                active += 1;
                assert_eq!(got[i].to_bits(), want[i].to_bits(), "active row {i}");
            } else if got[i].to_bits() != want[i].to_bits() {
                // Ruled out: its value at p = 0, inside like the exact one.
                assert_eq!(got[i].to_bits(), values[i].to_bits(), "row {i}");
                assert!(got[i] > lower[i] && got[i] < upper[i], "row {i}");
            }
        }
        assert!(active >= 1, "no row binds: the test needs a working set");
        // Bp + g = Σ w_i a_i.
        for j in 0..n {
            let aw: f64 = (0..rows).map(|i| w.w[i] * normals[i * n + j]).sum();
            assert!((w.p[j] + g[j] - aw).abs() < 1e-12, "stationarity {j}");
        }
    }

    #[test]
    fn unconstrained_minimum_when_no_row_binds() {
        let (out, w) = qp(
            &[2.0, 0.0, 0.0, 4.0],
            &[-2.0, -4.0],
            &[1.0, 1.0],
            &[0.0],
            &[-10.0],
            &[10.0],
            None,
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!((w.p[0] - 1.0).abs() < 1e-14 && (w.p[1] - 1.0).abs() < 1e-14);
        assert_eq!(w.w[0], 0.0);
    }

    #[test]
    fn active_rows_and_their_multipliers() {
        // min ½|p|² − p₀ − p₁ s.t. p₀ + p₁ ≤ 1, p₀ ≥ 0.8: p = (0.8, 0.2), forces
        // g + p = w₀ a₀ + w₁ a₁: (−0.2, −0.8) = w₀(1,1) + w₁(1,0) → w₀ = −0.8, w₁ = 0.6.
        let (out, w) = qp(
            &[1.0, 0.0, 0.0, 1.0],
            &[-1.0, -1.0],
            &[1.0, 1.0, 1.0, 0.0],
            &[0.0, 0.0],
            &[f64::NEG_INFINITY, 0.8],
            &[1.0, f64::INFINITY],
            None,
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!((w.p[0] - 0.8).abs() < 1e-12 && (w.p[1] - 0.2).abs() < 1e-12);
        assert!((w.w[0] + 0.8).abs() < 1e-12 && (w.w[1] - 0.6).abs() < 1e-12);
        assert_eq!(w.state[0], RowState::Upper);
        assert_eq!(w.state[1], RowState::Lower);
    }

    #[test]
    fn inconsistent_hard_rows_are_infeasible_and_elastic_rows_are_not() {
        // p ≥ 1 and p ≤ −1.
        let args = (
            [1.0],
            [0.0],
            [1.0, 1.0],
            [0.0, 0.0],
            [1.0, f64::NEG_INFINITY],
            [f64::INFINITY, -1.0],
        );
        let (out, _) = qp(&args.0, &args.1, &args.2, &args.3, &args.4, &args.5, None);
        assert_eq!(out, QpOutcome::Infeasible);
        // Elastic with γ = 10: minimise ½p² + 10(1 − p)₊ + 10(p + 1)₊: any p in [−1, 1] costs
        // 20 in penalty minus ... the optimum is p = 0 (both rows violated by 1, w = ±10).
        let (out, w) = qp(
            &args.0,
            &args.1,
            &args.2,
            &args.3,
            &args.4,
            &args.5,
            Some(10.0),
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!(w.p[0].abs() < 1e-12, "{:?}", w.p);
        assert_eq!(w.state[0], RowState::ElasticLow);
        assert_eq!(w.state[1], RowState::ElasticHigh);
        // A small weight leaves a single violated row partly unmet: ½p² + 0.5(1 − p)₊ → p = 0.5.
        let (out, w) = qp(
            &[1.0],
            &[0.0],
            &[1.0],
            &[0.0],
            &[1.0],
            &[f64::INFINITY],
            Some(0.5),
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!((w.p[0] - 0.5).abs() < 1e-12, "{:?}", w.p);
        assert_eq!(w.w[0], 0.5);
    }

    #[test]
    fn elastic_rows_come_back_when_the_point_moves_inside() {
        // ½p² with 10p ≥ 10 soft (γ = 0.02) tried first: alone it stays violated at p = 0.2
        // (w = γ); then the hard row p ≥ 2 moves p inside it, and it must return to w = 0.
        let soft = [true, false];
        let data = QpData {
            hessian: &[1.0],
            gradient: &[0.0],
            normals: &[10.0, 1.0],
            values: &[0.0, 0.0],
            lower: &[10.0, 2.0],
            upper: &[f64::INFINITY, f64::INFINITY],
            soft: &soft,
            weight: Some(0.02),
            max_iterations: 100,
            deadline: None,
            stop: None,
        };
        let mut w = DenseQp::default();
        w.set_warm_rows([0]);
        assert_eq!(w.solve(&data), QpOutcome::Optimal);
        assert!((w.p[0] - 2.0).abs() < 1e-12, "{:?}", w.p);
        assert_eq!(w.w[0], 0.0);
        assert_eq!(w.state[0], RowState::Inactive);
        assert!((w.w[1] - 2.0).abs() < 1e-12, "{:?}", w.w);
    }

    #[test]
    fn equalities_take_either_sign() {
        // min ½|p|² + p₀ s.t. p₀ + p₁ = 1: p = (0, 1), w = 1 from g + p = w a: (1, 1) = w(1, 1).
        let (out, w) = qp(
            &[1.0, 0.0, 0.0, 1.0],
            &[1.0, 0.0],
            &[1.0, 1.0],
            &[0.0],
            &[1.0],
            &[1.0],
            None,
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!(w.p[0].abs() < 1e-12 && (w.p[1] - 1.0).abs() < 1e-12);
        assert!((w.w[0] - 1.0).abs() < 1e-12);
        // = −1: the force has the other sign.
        let (out, w) = qp(
            &[1.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0],
            &[1.0, 1.0],
            &[0.0],
            &[-1.0],
            &[-1.0],
            None,
        );
        assert_eq!(out, QpOutcome::Optimal);
        assert!((w.p[0] + 0.5).abs() < 1e-12 && (w.w[0] + 0.5).abs() < 1e-12);
    }

    #[test]
    fn least_squares_forces_drop_the_step_term() {
        // ½·10⁶|p|² − p₀ − p₁ with p₀ + p₁ ≤ 10⁻⁹ (row value −10⁻⁹, bound 0): the QP's force
        // carries Bp = 5·10⁻⁴·(1, 1), −1 + 5·10⁻⁴; x is stationary with force −1 exactly.
        let data = QpData {
            hessian: &[1e6, 0.0, 0.0, 1e6],
            gradient: &[-1.0, -1.0],
            normals: &[1.0, 1.0],
            values: &[-1e-9],
            lower: &[f64::NEG_INFINITY],
            upper: &[0.0],
            soft: &[true],
            weight: None,
            max_iterations: 100,
            deadline: None,
            stop: None,
        };
        let mut w = DenseQp::default();
        assert_eq!(w.solve(&data), QpOutcome::Optimal);
        assert_eq!(w.state[0], RowState::Upper);
        assert!((w.w[0] + 1.0 - 5e-4).abs() < 1e-9, "{:?}", w.w);
        let mut forces = [f64::NAN];
        assert!(w.least_squares_forces(&data, &mut forces));
        assert!((forces[0] + 1.0).abs() < 1e-14, "{forces:?}");
        // Off the working set the force is 0.
        let data = QpData {
            gradient: &[1.0, 1.0],
            values: &[0.0],
            ..data
        };
        w.set_warm_rows([0]);
        assert_eq!(w.solve(&data), QpOutcome::Optimal);
        assert_eq!(w.state[0], RowState::Inactive);
        assert!(w.least_squares_forces(&data, &mut forces));
        assert_eq!(forces[0], 0.0);
    }

    #[test]
    fn the_fingerprint_follows_the_row_states() {
        // The elastic case above ends with one row elastic low and one elastic high.
        let (out, w) = qp(
            &[1.0],
            &[0.0],
            &[1.0, 1.0],
            &[0.0, 0.0],
            &[1.0, f64::NEG_INFINITY],
            &[f64::INFINITY, -1.0],
            Some(10.0),
        );
        assert_eq!(out, QpOutcome::Optimal);
        let fp = w
            .state
            .iter()
            .enumerate()
            .fold(0, |acc, (i, &s)| acc ^ state_code(i, s));
        assert_ne!(fp, 0);
        assert_eq!(w.fingerprint, fp);
        assert_ne!(
            state_code(0, RowState::Lower),
            state_code(0, RowState::Upper)
        );
        assert_ne!(
            state_code(0, RowState::Lower),
            state_code(1, RowState::Lower)
        );
        assert_eq!(state_code(7, RowState::Inactive), 0);
    }

    #[test]
    fn a_non_positive_definite_hessian_is_reported() {
        let (out, _) = qp(
            &[1.0, 2.0, 2.0, 1.0],
            &[0.0, 0.0],
            &[1.0, 0.0],
            &[0.0],
            &[0.0],
            &[1.0],
            None,
        );
        assert_eq!(out, QpOutcome::NotPositiveDefinite);
    }
}
