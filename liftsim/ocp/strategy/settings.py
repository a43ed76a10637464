"""The solver boundary: CasADi option dictionaries and what the solvers' return codes mean.

Option dictionaries are built here only, from :class:`~liftsim.options.Options`
(plus what a stage of the solve needs: a warm start, an iteration callback).
"""

from __future__ import annotations

from typing import Any

from liftsim.options import Options

_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small"}
_INFEASIBLE = {"Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility"}
_ITERATION_LIMIT = {"Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded",
                    "Maximum_WallTime_Exceeded", "User_Requested_Stop"}
#: fatrop's tolerance is unscaled (IPOPT scales its dual infeasibility by the
#: multipliers' size): this factor on ``Options.tolerance`` gives the same
#: optimum within 1e-5 on the paper lift without fatrop's slow last digits.
FATROP_TOLERANCE_FACTOR = 100.0
#: fatrop's return flag when it stops at its acceptable tolerance for
#: ``acceptable_iter`` iterations.
FATROP_ACCEPTABLE = 2
#: fatrop's return flag when it stops at ``max_iter`` with its steps still
#: accepted (a failed line search or restoration phase has flags of their own).
FATROP_MAX_ITERATIONS = 1
#: A warm start's barrier parameter: the guess is near an optimum, so the
#: interior point starts close to the boundary instead of far inside. With the
#: guess's multipliers (IPOPT) a small one pays: 8-12 iterations on the paper
#: lift from its own or a 10 % heavier load's solution, against 29-36 at 1e-3;
#: without them (fatrop) small values stall, 1e-4 is robust.
WARM_MU = 1e-4
WARM_MU_WITH_MULTIPLIERS = 1e-6
#: How far fatrop moves a warm start inside its bounds (``bound_push`` and
#: ``bound_frac``). A start read off a solved lift sits on the bounds its rules
#: made active; pushed in by 1e-6, fatrop's first steps were cut to a few
#: thousandths by the fraction-to-boundary rule. Over 72 solved lifts of the
#: population benchmark and the paper lift (session 14): 1e-6 took 33
#: iterations (median; mean 53), 1e-2 24 (34), 1e-1 22 (31), 3e-1 23 (30); the
#: paper lift 25, 17, 15 and 28. The optima stayed within 0.2 %, or found lower
#: ones (d005 4.5 % lower).
WARM_BOUND_PUSH = 0.1
#: fatrop's acceptable tolerance (``tol_acceptable``, held for ``acceptable_iter``
#: iterations) in a stage that continues a motion the solve has found itself (a
#: re-solve with more smoothing, a rule restored, and their further budgets and
#: switch rounds). Such stages often sat feasible to 1e-8 and within 1e-5 of their
#: final objective for 50-100 iterations while fatrop's unscaled dual
#: infeasibility crept from 1e-5 to its 1e-6 tolerance (d100-light's smoothing
#: re-solve: 362 iterations, now 37). Not for atlas starts: one that creeps is
#: often in a poorer optimum, and stopping it early made it the answer (d164-short
#: 49 % more effort, d128-light 15 %) where with the strict tolerance it runs out
#: of budget and the next start solves. Not for the lift-time ladder either: a
#: rung reached so was a lift time a solve from defaults did not reproduce.
FATROP_ACCEPTABLE_TOLERANCE = 3e-5


def status_of(stats: dict[str, Any], max_iterations: int) -> tuple[str, str]:
    """Liftsim's status and the solver's own message from ``nlpsol.stats()``.

    Returns:
        (``"success"``, ``"infeasible"``, ``"iteration_limit"`` or ``"solver_error"``,
        the solver's return status as text).
    """
    message = str(stats.get("return_status", "unknown"))
    if message in _SUCCESS:
        return "success", message
    if message in _INFEASIBLE:
        return "infeasible", message
    if message in _ITERATION_LIMIT:
        return "iteration_limit", message
    if "fatrop" in stats:  # fatrop reports a number; success is its own flag
        flag = stats["fatrop"].get("return_flag", -1)
        if stats.get("success"):
            return "success", f"fatrop: converged (flag {flag})"
        if flag == FATROP_ACCEPTABLE:
            # Converged to its acceptable tolerance; the caller checks feasibility.
            return "success", "fatrop: converged to the acceptable tolerance"
        if iterations(stats) >= max_iterations:
            return "iteration_limit", f"fatrop: iteration limit (flag {flag})"
        return "solver_error", f"fatrop: stopped (flag {flag})"
    return "solver_error", message


def iterations(stats: dict) -> int:
    """The iterations a solve ran, from its ``stats()``; -1 if unknown.

    fatrop's own count leaves out its restoration phase, which may run for most of
    a failed solve (103 counted against 1001 run on a 12 kg lift onto a 1.0 m
    table). Every iteration, restoration included, evaluates the Hessian once, so
    that count is used instead.
    """
    counted = int(stats.get("iter_count", -1))
    if "fatrop" in stats:
        return max(counted, int(stats.get("n_call_nlp_hess_l", -1)))
    return counted


def solver_options(options: Options, solver: str, warm: bool = False,
                   callback: Any = None, time_limit: float | None = None,
                   multipliers: bool = False, acceptable: bool = False) -> dict:
    """The CasADi/solver option dictionary of one stage.

    Args:
        options: the user's settings
        solver: ``"ipopt"`` or ``"fatrop"``
        warm: the stage starts from a near-optimal guess
        multipliers: the guess comes with multipliers (IPOPT uses them)
        callback: a ``casadi.Callback`` called every iteration, or None
        time_limit: wall time left for this stage [s], or None (IPOPT only:
            fatrop takes none)
        acceptable: fatrop may stop at :data:`FATROP_ACCEPTABLE_TOLERANCE` (the
            stage continues a motion already found)
    """
    opts: dict[str, Any] = {"print_time": False, "calc_lam_p": False}
    if callback is not None:
        opts["iteration_callback"] = callback
    if solver == "ipopt":
        opts.update({
            "ipopt.print_level": 5 if options.verbose else 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": options.max_iterations,
            "ipopt.tol": options.tolerance,
            "ipopt.constr_viol_tol": 1e-8,
            # "acceptable" must still mean feasible (IPOPT's default allows 1e-2)
            "ipopt.acceptable_constr_viol_tol": 1e-6,
            "ipopt.linear_solver": "mumps",
            "ipopt.mu_strategy": "monotone",
        })
        if time_limit is not None:
            opts["ipopt.max_wall_time"] = max(time_limit, 1e-3)
        if warm:
            mu = WARM_MU_WITH_MULTIPLIERS if multipliers else WARM_MU
            opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": mu,
                         "ipopt.warm_start_bound_push": 1e-6,
                         "ipopt.warm_start_mult_bound_push": 1e-6,
                         "ipopt.warm_start_slack_bound_push": 1e-6})
        return opts
    if solver == "fatrop":
        opts.update({
            # Always 5, the only level that prints the iteration table, which
            # FatropReport reads (and drops unless asked to echo it). fatrop's
            # print level outlives the solver that set it: after one nlpsol at 5,
            # another built at 0 printed its table too.
            "fatrop.print_level": 5,
            "fatrop.max_iter": options.max_iterations,
            "fatrop.tol": FATROP_TOLERANCE_FACTOR * options.tolerance,
            "fatrop.acceptable_iter": 5,
        })
        if acceptable:
            opts["fatrop.tol_acceptable"] = FATROP_ACCEPTABLE_TOLERANCE
        if warm:  # fatrop takes no multipliers: a small barrier
            opts.update({"fatrop.mu_init": WARM_MU, "fatrop.bound_push": WARM_BOUND_PUSH,
                         "fatrop.bound_frac": WARM_BOUND_PUSH})
        return opts
    raise ValueError(f"solver {solver!r} has no option set")  # Options validates
