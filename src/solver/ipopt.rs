//! Backend B: Ipopt through a small hand-written FFI to its C interface (`IpStdCInterface.h`,
//! Debian's coinor-libipopt-dev 3.11). Limited-memory Hessian; silent by default.
//!
//! Every callback catches panics (unwinding into C is undefined behaviour) and returns FALSE,
//! which stops Ipopt; the panic message becomes `Failed`. Solves are serialised by a global lock
//! because Debian's Ipopt uses the sequential MUMPS, whose global state is not thread-safe.

#![allow(unsafe_code)]

use std::ffi::CString;
use std::os::raw::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::Instant;

use super::evaluator::Evaluator;
use super::{
    panic_message, BackendResult, Nlp, OptionValue, ProblemData, SolveStatus, SolverSettings,
    WarmStart,
};

type Number = f64;
type Index = c_int;
type Bool = c_int;
const TRUE: Bool = 1;
const FALSE: Bool = 0;

#[repr(C)]
struct IpoptProblemInfo {
    _private: [u8; 0],
}
type IpoptProblem = *mut IpoptProblemInfo;

type EvalF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalGradF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalG = extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, *mut c_void) -> Bool;
type EvalJacG = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    *mut c_void,
) -> Bool;
type EvalH = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    *mut c_void,
) -> Bool;
type IntermediateCb = extern "C" fn(
    Index,
    Index,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Index,
    *mut c_void,
) -> Bool;

extern "C" {
    fn CreateIpoptProblem(
        n: Index,
        x_l: *mut Number,
        x_u: *mut Number,
        m: Index,
        g_l: *mut Number,
        g_u: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: EvalF,
        eval_g: EvalG,
        eval_grad_f: EvalGradF,
        eval_jac_g: EvalJacG,
        eval_h: EvalH,
    ) -> IpoptProblem;
    fn FreeIpoptProblem(problem: IpoptProblem);
    fn AddIpoptStrOption(problem: IpoptProblem, keyword: *mut c_char, val: *mut c_char) -> Bool;
    fn AddIpoptNumOption(problem: IpoptProblem, keyword: *mut c_char, val: Number) -> Bool;
    fn AddIpoptIntOption(problem: IpoptProblem, keyword: *mut c_char, val: c_int) -> Bool;
    fn SetIntermediateCallback(problem: IpoptProblem, cb: Option<IntermediateCb>) -> Bool;
    fn IpoptSolve(
        problem: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_l: *mut Number,
        mult_x_u: *mut Number,
        user_data: *mut c_void,
    ) -> c_int;
}

/// Serialises Ipopt solves (sequential MUMPS is not thread-safe).
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

/// Ipopt's own infinity (`nlp_lower_bound_inf` / `nlp_upper_bound_inf` default ∓1e19).
const IPOPT_INF: f64 = 1e20;

/// Ipopt's ApplicationReturnStatus name.
fn status_name(code: c_int) -> &'static str {
    match code {
        0 => "Solve_Succeeded",
        1 => "Solved_To_Acceptable_Level",
        2 => "Infeasible_Problem_Detected",
        3 => "Search_Direction_Becomes_Too_Small",
        4 => "Diverging_Iterates",
        5 => "User_Requested_Stop",
        6 => "Feasible_Point_Found",
        -1 => "Maximum_Iterations_Exceeded",
        -2 => "Restoration_Failed",
        -3 => "Error_In_Step_Computation",
        -4 => "Maximum_CpuTime_Exceeded",
        -10 => "Not_Enough_Degrees_Of_Freedom",
        -11 => "Invalid_Problem_Definition",
        -12 => "Invalid_Option",
        -13 => "Invalid_Number_Detected",
        -100 => "Unrecoverable_Exception",
        -101 => "NonIpopt_Exception_Thrown",
        -102 => "Insufficient_Memory",
        -199 => "Internal_Error",
        _ => "unknown Ipopt status",
    }
}

/// Our status for Ipopt's return code (`timed_out`: our wall-clock check stopped it).
fn map_status(code: c_int, timed_out: bool) -> SolveStatus {
    match code {
        0 => SolveStatus::Converged,
        1 | 6 => SolveStatus::Acceptable,
        2 => SolveStatus::LocallyInfeasible,
        -1 => SolveStatus::MaxIterations,
        -4 => SolveStatus::MaxTime,
        5 if timed_out => SolveStatus::MaxTime,
        _ => SolveStatus::Failed(format!("Ipopt {} ({code})", status_name(code))),
    }
}

/// Everything the callbacks need, behind Ipopt's `user_data` pointer.
struct Context<'a> {
    eval: Evaluator<'a>,
    rows: Vec<Index>,
    cols: Vec<Index>,
    panic: Option<String>,
    iterations: usize,
    began: Instant,
    max_time_s: f64,
    timed_out: bool,
}

/// Run `f` on the context unless an earlier callback panicked; a panic is recorded and FALSE
/// returned.
fn guarded(user_data: *mut c_void, f: impl FnOnce(&mut Context<'_>) -> bool) -> Bool {
    // SAFETY: user_data is the `&mut Context` passed to IpoptSolve, alive for the whole solve,
    // and Ipopt calls back on the solving thread only, one callback at a time.
    let ctx = unsafe { &mut *(user_data as *mut Context<'_>) };
    if ctx.panic.is_some() {
        return FALSE;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ctx))) {
        Ok(true) => TRUE,
        Ok(false) => FALSE,
        Err(payload) => {
            ctx.panic = Some(panic_message(&*payload));
            FALSE
        }
    }
}

/// A read-only view of Ipopt's x.
///
/// # Safety
/// `x` must point to `n` valid numbers.
unsafe fn x_slice<'x>(x: *mut Number, n: Index) -> &'x [f64] {
    std::slice::from_raw_parts(x, n as usize)
}

extern "C" fn eval_f(
    n: Index,
    x: *mut Number,
    _new: Bool,
    obj: *mut Number,
    ud: *mut c_void,
) -> Bool {
    guarded(ud, |ctx| {
        // SAFETY: Ipopt passes n numbers in x and one writable number in obj.
        let x = unsafe { x_slice(x, n) };
        match ctx.eval.values(x) {
            Some((f, _)) => {
                unsafe { *obj = f };
                true
            }
            None => false,
        }
    })
}

extern "C" fn eval_g(
    n: Index,
    x: *mut Number,
    _new: Bool,
    m: Index,
    g: *mut Number,
    ud: *mut c_void,
) -> Bool {
    guarded(ud, |ctx| {
        // SAFETY: Ipopt passes n numbers in x and m writable numbers in g.
        let x = unsafe { x_slice(x, n) };
        match ctx.eval.values(x) {
            Some((_, c)) => {
                if m > 0 {
                    unsafe { std::slice::from_raw_parts_mut(g, m as usize) }.copy_from_slice(c);
                }
                true
            }
            None => false,
        }
    })
}

extern "C" fn eval_grad_f(
    n: Index,
    x: *mut Number,
    _new: Bool,
    grad: *mut Number,
    ud: *mut c_void,
) -> Bool {
    guarded(ud, |ctx| {
        // SAFETY: Ipopt passes n numbers in x and n writable numbers in grad.
        let x = unsafe { x_slice(x, n) };
        match ctx.eval.derivatives(x) {
            Some((g, _)) => {
                unsafe { std::slice::from_raw_parts_mut(grad, n as usize) }.copy_from_slice(g);
                true
            }
            None => false,
        }
    })
}

#[allow(clippy::too_many_arguments)]
extern "C" fn eval_jac_g(
    n: Index,
    x: *mut Number,
    _new: Bool,
    _m: Index,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: *mut c_void,
) -> Bool {
    guarded(ud, |ctx| {
        let nele = nele as usize;
        if nele == 0 {
            return true;
        }
        if values.is_null() {
            // SAFETY: structure request: iRow and jCol hold nele writable indices.
            unsafe {
                std::slice::from_raw_parts_mut(i_row, nele).copy_from_slice(&ctx.rows);
                std::slice::from_raw_parts_mut(j_col, nele).copy_from_slice(&ctx.cols);
            }
            return true;
        }
        // SAFETY: value request: x holds n numbers, values nele writable numbers.
        let x = unsafe { x_slice(x, n) };
        match ctx.eval.derivatives(x) {
            Some((_, j)) => {
                unsafe { std::slice::from_raw_parts_mut(values, nele) }.copy_from_slice(j);
                true
            }
            None => false,
        }
    })
}

#[allow(clippy::too_many_arguments)]
extern "C" fn eval_h(
    _n: Index,
    _x: *mut Number,
    _new_x: Bool,
    _obj_factor: Number,
    _m: Index,
    _lambda: *mut Number,
    _new_lambda: Bool,
    _nele: Index,
    _i_row: *mut Index,
    _j_col: *mut Index,
    _values: *mut Number,
    _ud: *mut c_void,
) -> Bool {
    // Never called with hessian_approximation = limited-memory.
    FALSE
}

#[allow(clippy::too_many_arguments)]
extern "C" fn intermediate(
    _alg_mod: Index,
    iter_count: Index,
    _obj: Number,
    _inf_pr: Number,
    _inf_du: Number,
    _mu: Number,
    _d_norm: Number,
    _reg: Number,
    _alpha_du: Number,
    _alpha_pr: Number,
    _ls_trials: Index,
    ud: *mut c_void,
) -> Bool {
    guarded(ud, |ctx| {
        ctx.iterations = iter_count.max(0) as usize;
        if ctx.began.elapsed().as_secs_f64() >= ctx.max_time_s {
            ctx.timed_out = true;
            return false;
        }
        true
    })
}

/// Owns an IpoptProblem and frees it on drop.
struct Handle(IpoptProblem);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: created by CreateIpoptProblem, freed once.
        unsafe { FreeIpoptProblem(self.0) }
    }
}

impl Handle {
    fn set(&self, key: &str, value: &OptionValue) -> Result<(), String> {
        let k = CString::new(key).map_err(|_| format!("Ipopt option name {key:?} has a NUL"))?;
        // SAFETY: valid problem and NUL-terminated strings; Ipopt copies them.
        let ok = unsafe {
            match value {
                OptionValue::Int(v) => AddIpoptIntOption(self.0, k.as_ptr() as *mut c_char, *v),
                OptionValue::Num(v) => AddIpoptNumOption(self.0, k.as_ptr() as *mut c_char, *v),
                OptionValue::Str(v) => {
                    let v = CString::new(v.as_str())
                        .map_err(|_| format!("Ipopt option value {v:?} has a NUL"))?;
                    AddIpoptStrOption(self.0, k.as_ptr() as *mut c_char, v.as_ptr() as *mut c_char)
                }
            }
        };
        if ok == TRUE {
            Ok(())
        } else {
            Err(format!("Ipopt rejected option {key} = {value:?}"))
        }
    }
}

fn to_index(v: usize, what: &str) -> Result<Index, String> {
    Index::try_from(v).map_err(|_| format!("{what} = {v} is too large for Ipopt"))
}

pub(crate) fn solve(
    nlp: &mut dyn Nlp,
    problem: &ProblemData,
    warm: &WarmStart,
    settings: &SolverSettings,
) -> Result<BackendResult, String> {
    let began = Instant::now();
    let (n, m) = (problem.n, problem.m);
    let nnz = problem.structure.len();
    let clip =
        |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x.clamp(-IPOPT_INF, IPOPT_INF)).collect() };
    let (mut xl, mut xu) = (clip(&problem.x_lower), clip(&problem.x_upper));
    let (mut gl, mut gu) = (clip(&problem.c_lower), clip(&problem.c_upper));
    let mut ctx = Context {
        eval: Evaluator::new(nlp, n, m, nnz),
        rows: problem
            .structure
            .iter()
            .map(|&(r, _)| to_index(r, "row"))
            .collect::<Result<_, _>>()?,
        cols: problem
            .structure
            .iter()
            .map(|&(_, c)| to_index(c, "column"))
            .collect::<Result<_, _>>()?,
        panic: None,
        iterations: 0,
        began,
        max_time_s: settings.max_time_s,
        timed_out: false,
    };
    let _lock = IPOPT_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: arrays have the stated lengths; Ipopt copies the bounds.
    let raw = unsafe {
        CreateIpoptProblem(
            to_index(n, "n")?,
            xl.as_mut_ptr(),
            xu.as_mut_ptr(),
            to_index(m, "m")?,
            gl.as_mut_ptr(),
            gu.as_mut_ptr(),
            to_index(nnz, "Jacobian nonzeros")?,
            0,
            0,
            eval_f,
            eval_g,
            eval_grad_f,
            eval_jac_g,
            eval_h,
        )
    };
    if raw.is_null() {
        return Err("CreateIpoptProblem returned NULL (bad problem data)".into());
    }
    let handle = Handle(raw);
    use OptionValue::{Int, Num, Str};
    let mut options: Vec<(&str, OptionValue)> = vec![
        ("hessian_approximation", Str("limited-memory".into())),
        ("print_level", Int(if settings.verbose { 5 } else { 0 })),
        ("sb", Str("yes".into())),
        ("tol", Num(settings.tolerance)),
        ("constr_viol_tol", Num(settings.constraint_tolerance)),
        (
            "max_iter",
            Int(settings.max_iterations.min(c_int::MAX as usize) as c_int),
        ),
    ];
    if settings.max_time_s.is_finite() {
        options.push(("max_cpu_time", Num(settings.max_time_s.max(1e-9))));
    }
    let (mut mult_g, mut z_l, mut z_u) = (vec![0.0; m], vec![0.0; n], vec![0.0; n]);
    if let (Some(lambda), Some(nu)) = (&warm.constraint_multipliers, &warm.bound_multipliers) {
        if lambda.len() == m && nu.len() == n {
            mult_g.copy_from_slice(lambda);
            for (j, &v) in nu.iter().enumerate() {
                z_l[j] = (-v).max(0.0);
                z_u[j] = v.max(0.0);
            }
            options.extend([
                ("warm_start_init_point", Str("yes".into())),
                ("warm_start_bound_push", Num(1e-9)),
                ("warm_start_bound_frac", Num(1e-9)),
                ("warm_start_slack_bound_push", Num(1e-9)),
                ("warm_start_slack_bound_frac", Num(1e-9)),
                ("warm_start_mult_bound_push", Num(1e-9)),
                ("mu_init", Num(1e-9)),
            ]);
        }
    }
    for (k, v) in &options {
        handle.set(k, v)?;
    }
    for (k, v) in &settings.ipopt_options {
        handle.set(k, v)?;
    }
    // SAFETY: valid problem; the callback matches Intermediate_CB.
    unsafe { SetIntermediateCallback(handle.0, Some(intermediate)) };

    let mut x = problem.x0.clone();
    let mut g = vec![0.0; m];
    let mut obj = f64::NAN;
    // SAFETY: arrays have lengths n, m, m, n, n; ctx outlives the call and is only touched by
    // the callbacks on this thread.
    let code = unsafe {
        IpoptSolve(
            handle.0,
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut obj,
            mult_g.as_mut_ptr(),
            z_l.as_mut_ptr(),
            z_u.as_mut_ptr(),
            &mut ctx as *mut Context<'_> as *mut c_void,
        )
    };
    drop(handle);
    let status = match &ctx.panic {
        Some(msg) => SolveStatus::Failed(format!("panic in a callback: {msg}")),
        None => map_status(code, ctx.timed_out),
    };
    let solved = code >= 0 || code == -1 || code == -4;
    let nu: Vec<f64> = z_u.iter().zip(&z_l).map(|(u, l)| u - l).collect();
    Ok(BackendResult {
        status,
        backend_status: status_name(code).to_string(),
        x: if x.iter().all(|v| v.is_finite()) {
            x
        } else {
            problem.x0.clone()
        },
        constraint_multipliers: solved.then_some(mult_g),
        bound_multipliers: solved.then_some(nu),
        iterations: ctx.iterations,
        evaluations: ctx.eval.evaluations,
    })
}
