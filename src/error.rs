//! The crate's single error type.
//!
//! Every fallible constructor and solver in `randvib` returns [`Error`]. Variants carry
//! structured fields (what was wrong, where, which value) and their messages say how to fix the
//! input. Inputs are validated where they enter (constructors, the first call of a stepper), so
//! inner loops stay infallible; a stepper that nevertheless meets a non-finite number (a user
//! closure returning NaN, say) reports it instead of returning it.

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Everything that can go wrong in `randvib`.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A matrix or vector has the wrong shape.
    #[error(
        "{what} has shape {found:?} but {expected:?} is required: pass a matrix of the system's dimensions"
    )]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Required (rows, columns).
        expected: (usize, usize),
        /// Shape received (rows, columns).
        found: (usize, usize),
    },

    /// A NaN or infinite entry.
    #[error(
        "{what} has a non-finite entry {value} at ({row}, {col}): every entry must be a finite number"
    )]
    NonFinite {
        /// Which argument or quantity.
        what: &'static str,
        /// Row of the offending entry (0 for scalars).
        row: usize,
        /// Column of the offending entry (0 for scalars and vectors).
        col: usize,
        /// The offending value.
        value: f64,
    },

    /// A quantity that must be strictly positive is not (a step, a mass, a speed, a count).
    #[error("{what} must be strictly positive and finite, got {value}")]
    NonPositive {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
    },

    /// A quantity that must be non-negative is negative (a stiffness, a damping, a spectrum level).
    #[error("{what} must be non-negative and finite, got {value}")]
    Negative {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
    },

    /// A matrix that must be symmetric is not.
    #[error(
        "{what} must be symmetric but entries ({row}, {col}) and ({col}, {row}) differ by {difference:e}: symmetrize it, e.g. (M + Mᵀ)/2"
    )]
    NotSymmetric {
        /// Which matrix.
        what: &'static str,
        /// Row of the worst pair.
        row: usize,
        /// Column of the worst pair.
        col: usize,
        /// Absolute difference of the pair.
        difference: f64,
    },

    /// A matrix that must be positive semidefinite has a negative eigenvalue.
    #[error(
        "{what} must be positive semidefinite but has eigenvalue {min_eigenvalue:e}: a covariance or noise intensity cannot have negative variance in any direction; pass a symmetric positive semidefinite matrix (e.g. L Lᵀ, or clip the negative eigenvalues if they are round-off)"
    )]
    NotPositiveSemidefinite {
        /// Which matrix.
        what: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },

    /// A covariance passed to a step is not one: a negative variance, or a correlation beyond
    /// ±1 (`K_ij² > K_ii K_jj`), beyond round-off.
    #[error(
        "{what} is not a covariance: {violation} at entry ({row}, {col}) (excess {excess:e} relative to the largest variance); pass a symmetric positive semidefinite K"
    )]
    NotCovariance {
        /// Which matrix.
        what: &'static str,
        /// What is violated: `"negative variance"` or `"correlation beyond ±1"`.
        violation: &'static str,
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
        /// How far beyond the round-off allowance, relative to the largest variance.
        excess: f64,
    },

    /// A covariance step produced a matrix outside the positive semidefinite cone.
    #[error(
        "the {scheme} step from t = {t} with h = {h} lost positive semidefiniteness: {violation} at entry ({row}, {col}) (excess {excess:e} relative to the largest variance); take smaller steps (Crank–Nicolson stays positive for h·‖A‖ below about 2) or use the exponential stepper, which is positive by construction"
    )]
    LostPositivity {
        /// The stepper's name.
        scheme: &'static str,
        /// Start time of the step.
        t: f64,
        /// Step size.
        h: f64,
        /// What is violated: `"negative variance"` or `"correlation beyond ±1"`.
        violation: &'static str,
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
        /// How far beyond the round-off allowance, relative to the largest variance.
        excess: f64,
    },

    /// `A X + X B + C = 0` has no unique solution: eigenvalues `λ` of `A` and `μ` of `B` satisfy
    /// `λ + μ ≈ 0`.
    #[error(
        "{what} is singular or nearly so: eigenvalue {lambda_re}{lambda_im:+}i of the left matrix and {mu_re}{mu_im:+}i of the right matrix sum to (nearly) zero; for a Lyapunov equation A X + X Aᵀ + Q = 0 this means A has an eigenvalue pair symmetric about the imaginary axis (e.g. A is not stable)"
    )]
    SingularEquation {
        /// Which equation.
        what: &'static str,
        /// Real part of the eigenvalue of the left matrix.
        lambda_re: f64,
        /// Imaginary part of the eigenvalue of the left matrix.
        lambda_im: f64,
        /// Real part of the eigenvalue of the right matrix.
        mu_re: f64,
        /// Imaginary part of the eigenvalue of the right matrix.
        mu_im: f64,
    },

    /// A linear system that must be solved is singular (an LU pivot vanished).
    #[error("{what} is singular to working precision (pivot {pivot:e} in column {col}): {hint}")]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// Column where the factorization broke down.
        col: usize,
        /// Size of the offending pivot.
        pivot: f64,
        /// How to avoid it.
        hint: &'static str,
    },

    /// A system matrix that must be stable (all eigenvalues in the open left half-plane) is not.
    #[error(
        "{what} is not asymptotically stable: it has eigenvalue {re}{im:+}i with non-negative real part, so no stationary covariance exists; add damping or start from a given K(0)"
    )]
    Unstable {
        /// Which matrix.
        what: &'static str,
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part of the offending eigenvalue.
        im: f64,
    },

    /// An iterative kernel did not converge.
    #[error("{what} did not converge in {iterations} iterations: {hint}")]
    NoConvergence {
        /// Which algorithm.
        what: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// What usually causes it.
        hint: &'static str,
    },

    /// A name (degree of freedom, input point, output) that is not defined.
    #[error("unknown {kind} `{name}` (defined: {known}): define it before referring to it")]
    UnknownName {
        /// What kind of name (e.g. "degree of freedom").
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names that are defined, comma-separated (`"none"` if there are none).
        known: String,
    },

    /// A name defined twice.
    #[error("{kind} `{name}` is defined twice: names must be unique")]
    DuplicateName {
        /// What kind of name.
        kind: &'static str,
        /// The name given.
        name: String,
    },

    /// A value outside its admissible range (the message names the quantity; its `what`
    /// carries the remedy where the range alone does not make it plain).
    #[error("{what} = {value} is outside the admissible range [{min}, {max}]")]
    OutOfRange {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest admissible value.
        min: f64,
        /// Largest admissible value.
        max: f64,
    },

    /// A model that is structurally invalid (a degree of freedom with no mass, an input that
    /// reaches nothing, an empty list).
    #[error("invalid model: {what}: {hint}")]
    InvalidModel {
        /// What is wrong.
        what: &'static str,
        /// How to fix it.
        hint: &'static str,
    },

    /// An element of a model named by the user is invalid.
    #[error("invalid {kind} `{name}`: {problem}")]
    InvalidElement {
        /// The kind of element (mass, spring, damper, input).
        kind: &'static str,
        /// Its name or the names it connects.
        name: String,
        /// What is wrong and how to fix it.
        problem: &'static str,
    },
    /// The time derivative of an output does not exist as a process with finite variance: the
    /// output row `c` sees the white noise directly (`c B ≠ 0`, or `c A B ≠ 0` for the second
    /// derivative).
    #[error(
        "{what}: derivative of order {order} is not defined because the output row sees the white noise directly (|row · B| = {feedthrough:e} relative to the row and B); append a low-pass filter state to the model (or choose an output one integration further from the noise) so the derivative exists"
    )]
    NoDerivative {
        /// Which output or quantity.
        what: &'static str,
        /// Order of the derivative that does not exist (1 or 2).
        order: usize,
        /// Relative size of the offending feedthrough `|row · B|`.
        feedthrough: f64,
    },

    /// A spectral moment that a method needs is infinite (the output's spectrum decays too
    /// slowly: relative degree to the noise too low).
    #[error(
        "{what} needs the spectral moment λ{order}, which is infinite for this output (its spectrum decays too slowly: the output is fewer than {needed} integrations from the white noise); filter the output or use a method that needs only lower moments"
    )]
    InfiniteSpectralMoment {
        /// Which method or quantity.
        what: &'static str,
        /// Order of the infinite moment.
        order: usize,
        /// Integrations from the noise the moment requires.
        needed: usize,
    },

    /// An adaptive run could not continue: the step size its error control asks for fell
    /// below the resolution of the time axis.
    #[error(
        "the adaptive step size underflowed at t = {t}: h = {h:e} is below the smallest resolvable step {h_min:e} ({cause}); loosen rtol/atol, put a breakpoint at a discontinuity of the system near t, or check that the system is finite and smooth there"
    )]
    StepSizeUnderflow {
        /// Time at which the run stopped (the last accepted time).
        t: f64,
        /// The step size that was too small.
        h: f64,
        /// The smallest step size the run accepts at `t`.
        h_min: f64,
        /// Why the step kept shrinking.
        cause: &'static str,
    },

    /// An adaptive run spent its step budget before the end time.
    #[error(
        "the adaptive run spent its budget of {budget} steps (accepted and rejected) at t = {t} before the end time: the tolerance is too tight for this system (or the system is very stiff there); loosen rtol/atol, or raise AdaptiveOptions::max_steps"
    )]
    StepBudget {
        /// The last accepted time.
        t: f64,
        /// The budget (`AdaptiveOptions::max_steps`).
        budget: usize,
    },

    /// A run's covariance grew to the edge of the floating-point range: the system is
    /// unstable around `t` (or its units are badly scaled).
    #[error(
        "the covariance diverges at t = {t}: its largest variance {variance:e} is about to overflow; the system is unstable there (A(t) has an eigenvalue with positive real part), or its units are badly scaled; stop the run before t or rescale the states"
    )]
    Diverged {
        /// The last accepted time.
        t: f64,
        /// The largest variance `K_ii` at `t`.
        variance: f64,
    },

    /// Accumulators or histories that cannot be combined because their configuration differs.
    #[error("{what}: {hint}")]
    Incompatible {
        /// What cannot be combined.
        what: &'static str,
        /// What must agree.
        hint: &'static str,
    },

    /// A result that double precision cannot resolve reliably: its condition number is too
    /// large (for the matrix exponential: about `1/ε` or more, so not even its leading digit
    /// would be reliable; for an eigen-decomposition closed form: a nearly defective matrix).
    #[error(
        "{what} cannot be computed reliably in double precision: its condition number is about {condition:e}; {hint}"
    )]
    IllConditioned {
        /// Which computation.
        what: &'static str,
        /// Estimated relative condition number.
        condition: f64,
        /// How to avoid it.
        hint: &'static str,
    },

    /// An output variance `c K cᵀ` that is NaN, infinite (overflow) or negative beyond
    /// round-off: the covariance is not positive semidefinite in that output's direction, or
    /// the output row or the covariance is not finite or too large to square.
    #[error(
        "output {output} at t = {t} has variance {variance:e} (c K cᵀ; round-off allows down to −{allowance:e}): a variance must be finite and non-negative; a negative one means the covariance left the positive semidefinite cone (take smaller steps or use the exponential stepper), a NaN or infinite one a non-finite or overflowing K or output row (rescale the outputs' units)"
    )]
    InvalidVariance {
        /// Index of the output (row of the output map).
        output: usize,
        /// Time of the observation.
        t: f64,
        /// The computed variance (NaN, infinite or negative).
        variance: f64,
        /// The round-off allowance below zero that was exceeded.
        allowance: f64,
    },

    /// Moments that cannot belong to one Gaussian process: the covariance `K` an observer is
    /// given and the pre-envelope covariance `C` it propagates itself (or the `λ₀, λ₁, λ₂`
    /// of a user's [`EnvelopeMoments`](crate::response::EnvelopeMoments)) violate
    /// Cauchy–Schwarz `λ₁² ≤ λ₀λ₂`, or `K` gives an output variance the system from the same
    /// start does not have, beyond the documented round-off and discretization allowance.
    #[error(
        "{what} at t = {t} does not belong to the pre-envelope covariance of the same system and start: for output {output}, {quantity} = {ratio} is beyond 1 ± {allowance:e} (round-off and discretization); {hint}"
    )]
    InconsistentCovariance {
        /// Which argument (names `k` for a covariance passed in).
        what: &'static str,
        /// Index of the output (row of the output map; 0 for a single row).
        output: usize,
        /// Time of the observation.
        t: f64,
        /// Which ratio is violated: `λ₁²/(λ₀λ₂)` (Cauchy–Schwarz) or a variance over the
        /// system's own.
        quantity: &'static str,
        /// The ratio found.
        ratio: f64,
        /// The allowance beyond 1 (Cauchy–Schwarz) or around 1 (variances).
        allowance: f64,
        /// How to fix it.
        hint: &'static str,
    },

    /// A θ-method step whose implicit equation is singular: two eigenvalues of `A(t + h)` sum
    /// to (nearly) `1/(θh)`, so `I/2 − θhA` has an eigenvalue pair summing to zero.
    #[error(
        "the {scheme} step from t = {t} with h = {h} (θ = {theta}) is singular: two eigenvalues of A(t + h) sum to {eigenvalue_sum:e}, (nearly) 1/(θh) = {critical:e}; take a smaller step (h < 1/(θ·{eigenvalue_sum:e})) or use the exponential stepper"
    )]
    SingularStep {
        /// The stepper's name.
        scheme: &'static str,
        /// Start time of the step.
        t: f64,
        /// Step size.
        h: f64,
        /// The θ parameter.
        theta: f64,
        /// Real part of the offending eigenvalue sum `λ + μ` of `A(t + h)`.
        eigenvalue_sum: f64,
        /// `1/(θh)`.
        critical: f64,
    },

    /// A system matrix evaluated at time `t` has a non-finite entry (a user closure, a speed
    /// law or a parameter that is not valid at that time).
    #[error(
        "{what} at t = {t} has a non-finite entry {value} at ({row}, {col}): the system is not defined at this time; check the parameters and closures (speeds, profiles) the model evaluates at t, or stop the run before it"
    )]
    SystemNotFinite {
        /// Which matrix.
        what: &'static str,
        /// Time of the evaluation.
        t: f64,
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry (0 for vectors).
        col: usize,
        /// The offending value.
        value: f64,
    },

    /// Writing a result (a CSV file) failed.
    #[error(
        "cannot write {what}: {message} ({kind:?}); check that the directory exists and is writable"
    )]
    Io {
        /// The file or stream written.
        what: String,
        /// The kind of the operating system's error.
        kind: std::io::ErrorKind,
        /// The operating system's message.
        message: String,
    },
    /// A case of a parameter sweep panicked; the panic was caught and the other cases ran.
    #[error(
        "sweep case {case} panicked: {message}; the other cases were completed; return an error from the case closure instead of panicking, or exclude the parameters that cause it"
    )]
    CasePanicked {
        /// Index of the case in the case list.
        case: usize,
        /// The panic's message (`"unknown panic payload"` if it was not a string).
        message: String,
    },

    /// An error that another process of a distributed run reported; only its message travels.
    #[error("{message} (reported by MPI rank {rank})")]
    Remote {
        /// The rank that met the error.
        rank: usize,
        /// The error's message on that rank.
        message: String,
    },

    /// A distributed entry point was called without an initialized MPI environment (or after
    /// it was finalized).
    #[error(
        "{what} needs an initialized MPI environment: call mpi::initialize() at the start of main, keep the returned universe alive until the run returns, and launch the program with mpirun"
    )]
    MpiNotInitialized {
        /// Which entry point.
        what: &'static str,
    },

    /// The processes of a distributed run disagree (different case lists or configurations)
    /// or a message between them was malformed.
    #[error("{what}: {hint}")]
    Distributed {
        /// What disagreed.
        what: &'static str,
        /// How to fix it.
        hint: &'static str,
    },
}

/// The defined names as an [`Error::UnknownName`] lists them: comma-separated, or `"none"`.
pub(crate) fn name_list<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let list: Vec<&str> = names.into_iter().collect();
    if list.is_empty() {
        "none".to_owned()
    } else {
        list.join(", ")
    }
}
