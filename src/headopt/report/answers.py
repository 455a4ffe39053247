"""The answer of a simulation or design-comparison study, in a few sentences.

Read from the study's summary (as ``summary.json`` stores it): how well the head feeds and
delimbs the stems (the shares of stems it cannot process and whose first attack stalls,
with their intervals; energy and time per metre), what the paper's reference case gives
beside the paper, and which design wins a comparison and by how much; for a sensitivity
study each output's mean with its interval, the stems' stall shares (Wilson) and the
inputs that matter most; for a design study the optimum's design values, how much each
objective gains on the reference design and what the simulator's verification says.
Engineering units (kN, kN·m, kW, MPa, mm, kJ/m, s/m) and three significant figures. The
report opens with these lines and ``headopt run`` ends with them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from headopt.report.numbers import counted, engineering_unit, in_engineering_units, share_of
from headopt.report.numbers import significant as sig
from headopt.uq.intervals import wilson
from headopt.uq.power import share_half_width

__all__ = ["simulation_answer", "comparison_answer", "sensitivity_answer", "design_answer"]

#: KPI -> (scale, unit, words) for the sentences
_SHOWN = {"energy_per_metre_kJ_m": (1.0, "kJ/m", "energy"),
          "time_per_metre_s_m": (1.0, "s/m", "time"),
          "peak_roller_torque_Nm": (1e-3, "kN·m", "peak roller torque"),
          "peak_power_kW": (1.0, "kW", "peak power"),
          "mean_power_kW": (1.0, "kW", "mean power")}


def _share(rec: Mapping[str, Any]) -> str:
    return (f"{share_of(rec['stalled'], rec['n'])}, {sig(rec['probability'])} "
            f"[{sig(rec['lower'])}, {sig(rec['upper'])}]")


def _kpis(kpis: Mapping[str, Any], names) -> str:
    parts = []
    for k in names:
        v = kpis.get(k)
        if isinstance(v, (int, float)):
            scale, unit, words = _SHOWN[k]
            parts.append(f"{words} {sig(v * scale)} {unit}" if v == v
                         else f"{words} per metre undefined (the head did not feed the stem)")
    return ", ".join(parts)


#: the half-width a share's interval is said to narrow to, and the most stems searched
_NARROW, _MOST_STEMS = 0.1, 5000


def _stems_for(share: float, target: float = _NARROW) -> int | None:
    """Stems whose 95 % Wilson interval of ``share`` is at most ``± target`` wide."""
    for n in range(2, _MOST_STEMS + 1):
        if share_half_width(int(round(share * n)), n) <= target:
            return n
    return None


def _how_sure(records: list[Mapping[str, Any]]) -> str | None:
    """How wide the population cases' shares are and how many stems would narrow them."""
    shares = [rec[w] for rec in records for w in ("cannot_process", "first_attack")
              if rec[w].get("n")]
    if not shares:
        return None
    n = min(int(r["n"]) for r in shares)
    widest = max(share_half_width(int(r["stalled"]), int(r["n"])) for r in shares)
    stems = counted(n, "stem") if all(int(r["n"]) == n for r in shares) else (
        f"at least {counted(n, 'stem')}")
    if widest <= _NARROW:
        return f"How sure: on {stems} every share is known to within ±{sig(widest)} (95 %)."
    need = [_stems_for(float(r["probability"])) for r in shares]
    more = (f"; about {counted(max(need), 'stem')} would narrow every one to "
            f"±{sig(_NARROW)} (at the shares seen)" if all(need) else "")
    return (f"How sure: on {stems} the shares' 95 % intervals are up to ±{sig(widest)} "
            f"wide{more}.")


def simulation_answer(summary: Mapping[str, Any]) -> list[str]:
    """The answer of a ``simulation`` study: the population first, then the paper's case."""
    lines, population = [], []
    trunks = summary.get("case_trunks") or {}
    outcomes = summary.get("stall_outcomes") or {}
    for case, trunk in trunks.items():
        rec, kpis = outcomes.get(case), summary.get(case) or {}
        if trunk != "population" or not rec:
            continue
        lines.append(f"{case}: the head cannot process {_share(rec['cannot_process'])} "
                     f"(95 % Wilson); the first attack stalls on "
                     f"{_share(rec['first_attack'])}; "
                     f"{counted(rec['attempts_per_stem'], 're-attack')} and "
                     f"{sig(rec['reattack_time_s'])} s lost per stem; "
                     + (f"{counted(kpis['branches_uncut'], 'branch', 'branches')} per stem "
                        "left uncut (passed by a knife pushed off the stem, or not reached); "
                        if isinstance(kpis.get("branches_uncut"), (int, float)) else "")
                     + _kpis(kpis, ("energy_per_metre_kJ_m", "time_per_metre_s_m")) + ".")
        population.append(rec)
    sure = _how_sure(population)
    if sure:
        lines.append(sure)
    targets = summary.get("paper_targets") or {}
    shown = set()
    for t in targets.values():
        case = t.get("case")
        if not case or trunks.get(case) == "population" or case in shown:
            continue
        shown.add(case)
        lines.append(f"{case} (the paper's standard trunk): "
                     + _kpis(summary.get(case) or {}, ("peak_roller_torque_Nm",
                                                       "peak_power_kW", "mean_power_kW",
                                                       "energy_per_metre_kJ_m"))
                     + " (peaks of the branch contacts).")
    judged = [(f, t) for f, t in targets.items() if t.get("met") is not None]
    if judged:
        missed = [f for f, t in judged if not t["met"]]
        within = len(judged) - len(missed)
        lines.append(f"Beside the paper: {share_of(within, len(judged), 'figure')} "
                     + ("lies" if within == 1 else "lie") + " within "
                     + ("its band" if len(judged) == 1 else "their bands")
                     + (f"; missed: {'; '.join(missed)}" if missed else "") + ".")
    if not lines:  # cases on named trunks only, no paper comparison
        for case in trunks:
            lines.append(f"{case}: " + _kpis(summary.get(case) or {},
                                             ("energy_per_metre_kJ_m", "time_per_metre_s_m",
                                              "peak_roller_torque_Nm", "peak_power_kW")))
    return lines


#: the KPIs a comparison's answer says (a designer wants each lower), in the order said,
#: with their words; a per-stem 0/1 KPI's difference is a difference of shares
_COMPARED = {"cannot_process": "cannot-process share",
             "first_attack_stall": "first-attack stall share",
             "stall_probability": "stall share",
             "energy_per_metre_kJ_m": "energy per metre",
             "time_per_metre_s_m": "time per metre"}


def _signed(value: float, scale: float = 1.0) -> str:
    text = sig(value * scale)
    return text if text.startswith("-") or text in ("0", "NaN") else "+" + text


def _difference_text(kpi: str, d: Mapping[str, Any]) -> tuple[str, int]:
    """One KPI's difference with its interval, and its sign if shown (-1, 0 or +1).

    A 0/1 KPI (``interval`` "exact paired share") is judged by its exact McNemar test,
    any other by whether its interval excludes zero.
    """
    scale, unit, _ = engineering_unit(kpi)
    unit = f" {unit}" if unit else ""
    lo, hi = d.get("ci95") or (None, None)
    text = f"{_COMPARED[kpi]} {_signed(d['mean_difference'], scale)}"
    have = isinstance(lo, (int, float)) and isinstance(hi, (int, float))
    if have:
        text += f" [{sig(lo * scale)}, {sig(hi * scale)}]"
    text += unit
    rel = d.get("relative")
    if unit and isinstance(rel, (int, float)) and rel == rel and rel != 0:
        text += f" ({_signed(100.0 * rel)} %)"
    p = d.get("p_value")
    if d.get("interval") == "exact paired share" and isinstance(p, (int, float)):
        text += f" (exact; McNemar p = {sig(p)})"
        shown = p < 0.05 and d["mean_difference"] != 0
    else:
        shown = have and (hi < 0 or lo > 0)
    return text, (0 if not shown else (1 if d["mean_difference"] > 0 else -1))


def _listed(words: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def comparison_answer(summary: Mapping[str, Any]) -> list[str]:
    """Which design wins each KPI against the baseline, by how much, and how sure.

    A per-stem 0/1 KPI (cannot-process, first-attack stall) as the difference of the two
    shares with its exact interval and the exact McNemar test; energy and time per metre
    with their paired t-intervals, in kJ/m and s/m and as a share of the baseline's mean.
    """
    baseline = summary.get("baseline")
    lines = []
    for case, diffs in (summary.get("differences") or {}).items():
        kpis = [k for k in _COMPARED if (diffs.get(k) or {}).get("mean_difference")
                is not None]
        if "first_attack_stall" in kpis and "stall_probability" in kpis:
            kpis.remove("stall_probability")  # the same stems: said once
        if not kpis:
            continue
        parts, better, worse, even = [], [], [], []
        for kpi in kpis:
            text, sign = _difference_text(kpi, diffs[kpi])
            parts.append(text)
            {-1: better, 1: worse, 0: even}[sign].append(_COMPARED[kpi])
        said = ([f"better on {_listed(better)}"] if better else []) + (
            [f"worse on {_listed(worse)}"] if worse else []) + (
            [f"no difference shown on {_listed(even)}"] if even else [])
        n = diffs[kpis[0]].get("n_pairs")
        on = f", paired on {counted(n, 'stem')}" if isinstance(n, int) else ", paired"
        lines.append(f"{case} against {baseline} ({case} minus {baseline}{on}, 95 %): "
                     + "; ".join(said) + ". " + "; ".join(parts)[:1].upper()
                     + "; ".join(parts)[1:] + ".")
    return lines


#: the per-stem 0/1 outputs of a sensitivity study and what a share of them says
_SHARES = {"cannot_process": "stems the head cannot process",
           "first_attack_stall": "stems on which the first attack stalls",
           "stalls": "stems with at least one stall",
           "stall": "samples that stall (feed capacity below the peak cutting force)",
           "body_contact": "samples whose drum touches the trunk"}
#: inputs named in a ranking at most
_TOP = 3


def _interval(lo: Any, hi: Any, scale: float = 1.0) -> str:
    if isinstance(lo, (int, float)) and isinstance(hi, (int, float)):
        return f" [{sig(lo * scale)}, {sig(hi * scale)}]"
    return ""


def _share_line(out: str, st: Mapping[str, Any], exceed: Mapping[str, Any] | None) -> str:
    """A 0/1 output's share with its Wilson interval (from the exceedance when given)."""
    if exceed and exceed.get("n"):
        k, n = int(exceed["count"]), int(exceed["n"])
        p, lo, hi = exceed["probability"], exceed["lower"], exceed["upper"]
    else:
        n = int(st.get("n", 0))
        k = int(round(float(st.get("mean", 0.0)) * n))
        p = k / n if n else float("nan")
        lo, hi = wilson(k, n) if n else (float("nan"), float("nan"))
    return (f"Share of {_SHARES[out]}: {sig(p)} [{sig(lo)}, {sig(hi)}] "
            f"(95 % Wilson, {k} of {n}).")


def _s1_text(rec: Mapping[str, Any]) -> str:
    """A first-order index as read: a negative one within its half-width of zero is 0.

    An index is a share of the variance, never below zero; an estimate below zero by less
    than its bootstrap half-width is sampling noise about zero and reads ``S1 ≈ 0``.
    """
    s1, conf = rec.get("S1"), rec.get("S1_conf")
    text = f"S1 {sig(s1)} ± {sig(conf)}"
    if (isinstance(s1, (int, float)) and isinstance(conf, (int, float)) and s1 < 0
            and s1 + conf >= 0):
        return f"S1 ≈ 0: {sig(s1)} ± {sig(conf)}"
    return text


def _ranking(summary: Mapping[str, Any], key: str) -> str | None:
    """The top inputs of one Sobol or Morris result, with their indices and intervals."""
    method, out = key.split("_", 1)
    indices = {name: rec for name, rec in summary[key].items() if isinstance(rec, Mapping)}
    measure = "ST" if method == "sobol" else "mu_star"
    ranked = sorted(indices.items(), key=lambda kv: -abs(kv[1].get(measure) or 0.0))
    ranked = [(n, r) for n, r in ranked if (r.get(measure) or 0.0) > 0][:_TOP]
    if not ranked:
        return None
    if method == "sobol":
        parts = [f"{name} ST {sig(r['ST'])} ± {sig(r.get('ST_conf'))} ({_s1_text(r)})"
                 for name, r in ranked]
        return (f"{engineering_unit(out)[2]}: the inputs that matter most (Sobol total "
                f"index ± 95 % bootstrap half-width): " + "; ".join(parts) + ".")
    scale, unit, bare = engineering_unit(out)
    unit = f" {unit}" if unit else ""
    parts = [f"{name} mu* {sig(r['mu_star'] * scale)}"
             + (f" ± {sig(r['mu_star_conf'] * scale)}" if r.get("mu_star_conf") is not None
                else "") + unit
             + (f" (sigma {sig(r['sigma'] * scale)})" if r.get("sigma") is not None else "")
             for name, r in ranked]
    return (f"{bare}: the inputs that matter most (Morris mu* ± 95 % bootstrap "
            f"half-width, over each input's range): " + "; ".join(parts) + ".")


def sensitivity_answer(summary: Mapping[str, Any]) -> list[str]:
    """The answer of a ``monte_carlo``, ``sobol`` or ``morris`` study.

    Each output's mean with its 95 % interval in engineering units (a per-stem 0/1
    output as a share with its Wilson interval), any other exceedance, the top inputs of
    each Sobol (total index) and Morris (mu*) ranking, and the failed samples.
    """
    shares, lines, shares_said = [], [], set()  # the stall shares first, then the means
    exceedance = summary.get("exceedance") or {}
    for out, est in exceedance.items():  # a count above 0.5: the share of stems with one
        if out in _SHARES and est.get("threshold") == 0.5 and est.get("n"):
            shares.append(_share_line(out, {}, est))
            shares_said.add(out)
    for out, st in (summary.get("statistics") or {}).items():
        if out in shares_said:
            if st.get("max", 1.0) <= 1.0:
                continue  # a 0/1 output: its mean is the share
        elif out in _SHARES and st.get("min", 0.0) >= 0.0 and st.get("max", 1.0) <= 1.0:
            shares.append(_share_line(out, st, None))
            continue
        scale, unit, bare = engineering_unit(out)
        bare = "stalls per stem" if out == "stalls" else bare
        unit = f" {unit}" if unit else ""
        undefined = int(st.get("n_undefined", 0))
        over = (f"{counted(int(st.get('n', 0)), 'sample')} that define it; undefined in "
                f"{undefined}: stems the head did not feed" if undefined
                else counted(int(st.get("n", 0)), "sample"))
        lines.append(f"{bare}: mean {sig(st.get('mean', float('nan')) * scale)}"
                     + _interval(st.get("mean_lower"), st.get("mean_upper"), scale)
                     + f"{unit} (95 %, {over}).")
    lines = shares + lines
    for out, est in exceedance.items():
        if out in shares_said:
            continue  # said as the share above
        limit = in_engineering_units(out, est["threshold"])
        lines.append(f"P({engineering_unit(out)[2]} > {limit}) = {sig(est['probability'])}"
                     f" [{sig(est['lower'])}, {sig(est['upper'])}] (95 % Wilson).")
    for key in summary:
        if key.startswith(("sobol_", "morris_")) and isinstance(summary[key], Mapping):
            line = _ranking(summary, key)
            if line:
                lines.append(line)
    if summary.get("failed"):
        lines.append(f"{share_of(summary['failed'], summary.get('evaluations'), 'sample')} "
                     "failed (see the warnings).")
    return lines


def _quantity_text(text: Any) -> str:
    """A head-block value (``"38.9625 kN"``, ``36``) with three significant figures."""
    if isinstance(text, str):
        number, _, unit = text.partition(" ")
        try:
            return f"{sig(float(number))} {unit}".strip()
        except ValueError:
            return text
    return sig(text)


def _design_text(summary: Mapping[str, Any]) -> str:
    """The final design's values in engineering units (the head block when there is one)."""
    design = summary.get("design") or {}
    head = (summary.get("optimum_head") or {}).get("design") or {}
    if head:
        names = [n for n in design if n in head]
        if "clamp_pressure" in design and "clamp_force" in head:
            names.append("clamp_force")
        return ", ".join(f"{n.replace('_', ' ')} {_quantity_text(head[n])}" for n in names)
    units = summary.get("design_units") or {}
    return ", ".join(f"{n.replace('_', ' ')} {in_engineering_units(n, v, units.get(n, '1'))}"
                     for n, v in design.items())


def _gain(name: str, value: float, reference: Any, sense: str, unit: str) -> str:
    scale, eng, bare = engineering_unit(name, unit)
    text = f"{bare} {in_engineering_units(name, value, unit)}"
    if not isinstance(reference, (int, float)) or reference != reference:  # NaN
        return text
    gain = (value - reference) * (1.0 if sense == "maximize" else -1.0)
    rel = f" ({sig(100.0 * abs(gain) / abs(reference))} %)" if reference else ""
    word = "better" if gain > 0 else ("worse" if gain < 0 else "unchanged")
    return (f"{text} (reference {in_engineering_units(name, reference, unit)}: {word} by "
            f"{sig(abs(gain) * scale)}{' ' + eng if eng else ''}{rel})")


#: how the verification's KPIs read (its stall_probability is the study's stall outcome's
#: share, cannot-process by default)
_VERIFIED = {"stall_probability": "stall share"}


def _verification_text(ver: Mapping[str, Any]) -> str:
    verdict = "confirmed" if ver.get("confirmed") else "not confirmed"
    line = (f"Verification in the {ver.get('fidelity', '')} simulator on "
            f"{counted(ver.get('n_trees'), 'held-out stem')}: {verdict}"
            + (f" ({ver['reason']})" if ver.get("reason") else ""))
    parts = []
    for row in ver.get("table") or []:
        if not row.get("target"):
            continue
        scale, unit, bare = engineering_unit(row["kpi"])
        bare = _VERIFIED.get(row["kpi"], bare)
        unit = f" {unit}" if unit else ""
        part = (f"{bare} {sig(row['optimised_mean'] * scale)} against "
                f"{sig(row['reference_mean'] * scale)}{unit}, difference "
                f"{sig(row['difference_mean'] * scale)}"
                + _interval(row.get("ci_low"), row.get("ci_high"), scale) + unit)
        if row.get("stems_needed") and row.get("asked_difference") is not None:
            part += (f"; {counted(row['stems_needed'], 'stem')} would resolve a difference of "
                     f"{sig(row['asked_difference'] * scale)}{unit}")
        parts.append(part)
    return line + (". " + "; ".join(parts) if parts else "") + "."


def _held(check: Mapping[str, Any], alpha: Any) -> str:
    """A chance check's verdict: holds, violated (its interval above alpha) or not shown."""
    if check.get("holds"):
        return "holds"
    low = check.get("ci_low")
    if isinstance(low, (int, float)) and isinstance(alpha, (int, float)) and low > alpha:
        return "violated"
    need = check.get("would_need")
    if not (isinstance(need, (list, tuple)) and len(need) == 2):
        return "not shown met"
    return (f"not shown met: about {counted(need[0], 'stem')} with "
            + ("no stall" if not need[1] else f"at most {counted(need[1], 'stall')}")
            + " would show it")


def _chance_text(ending: Mapping[str, Any]) -> str | None:
    fresh, sim = ending.get("fresh_sample_check") or {}, ending.get("simulator_check")
    if not fresh:
        return None
    alpha = fresh.get("alpha")
    line = (f"Chance constraint P(stall) <= {sig(alpha)}: closed form on "
            f"{counted(fresh.get('n'), 'fresh scenario')} {sig(fresh.get('probability'))}"
            + _interval(fresh.get("ci_low"), fresh.get("ci_high"))
            + f" ({_held(fresh, alpha)})")
    if sim:
        line += (f"; {sim.get('fidelity', '')} simulator {share_of(sim['stalls'], sim['n'])}, "
                 f"{sig(sim['probability'])}" + _interval(sim["ci_low"], sim["ci_high"])
                 + f" ({_held(sim, sim.get('alpha', alpha))})")
    if ending.get("feasible"):
        return line + "; the design is feasible."
    if sim and sim.get("holds"):
        # the study's target is the simulator's outcome per stem; the closed form counts a
        # branch the rollers cannot push quasi-statically, which the simulator's stems
        # (momentum, re-attacks, knives pushed open) need not stall on
        return line + ("; the study's target, the simulator's share, is met; the closed "
                       "form (per branch, quasi-static) is not.")
    return line + "; the design is not shown feasible."


def _step_text(step: Mapping[str, Any]) -> str:
    """The simulated design step: what it searched and what its design changed."""
    start, end = step["start_objective"], step["objective"]
    trees = step.get("trees") or {}
    how = ", ".join(x for x in (
        str(step["optimiser"]).partition("(")[2].rstrip(")") or str(step["optimiser"])
        if step.get("optimiser") else "",
        f"{counted(step['evaluations'], 'evaluation')}" if step.get("evaluations") else "",
        f"{counted(trees['n'], 'stem')}" if trees.get("n") else "",
        f"{(step.get('settings') or {}).get('fidelity')} model"
        if (step.get("settings") or {}).get("fidelity") else "") if x)
    kpis, before = step.get("kpis") or {}, step.get("start_kpis") or {}
    moved = []
    for kpi, value in kpis.items():
        was = before.get(kpi)
        if kpi in step.get("settings", {}).get("weights", {}) and isinstance(was, (int, float)):
            scale, unit, bare = engineering_unit(kpi)
            bare = _VERIFIED.get(kpi, bare)
            moved.append(f"{bare} {sig(value * scale)}" + (f" (from {sig(was * scale)})"
                                                           if value != was else "")
                         + (f" {unit}" if unit else ""))
    if isinstance(start, (int, float)) and isinstance(end, (int, float)) and end < start:
        gain = f"its weighted objective {sig(100.0 * (start - end) / abs(start))} % lower"
    else:
        gain = "no design better than its start found"
    text = (f"Simulated design step ({how}): {gain}" + ("; " + ", ".join(moved)
                                                       if moved else "") + ".")
    fresh = step.get("retest")
    if fresh:
        text += (f" Its best candidate on {counted(fresh['trees']['n'], 'fresh stem')} (seed "
                 f"{fresh['trees']['seed']}): "
                 + ("accepted" if step.get("accepted") else "not accepted, the start "
                    "design is kept") + f" ({fresh['reason']}).")
    return text


def design_answer(summary: Mapping[str, Any]) -> list[str]:
    """The answer of an ``optimisation`` or ``robust_optimisation`` study.

    The verdict first: the verification in the simulator with its intervals (where the
    study verifies), then the final design's values (the head the verification
    simulates), the optimiser's status and each objective at the optimum against the
    reference design (better or worse, by how much), the closed-form robust solve and its
    chance constraint, and the simulated design step's gain.
    """
    senses = summary.get("objective_senses") or {}
    units = summary.get("objective_units") or {}
    refs = summary.get("reference_objectives") or {}
    objectives = summary.get("objectives") or {}
    ver = summary.get("verification")
    lines = [_verification_text(ver)] if ver else []
    design = _design_text(summary)
    if design:
        lines.append(f"Final design: {design}.")
    lines.append(f"Optimiser: {summary.get('status')}"
                 + (": " + "; ".join(_gain(n, v, refs.get(n), senses.get(n, "minimize"),
                                          units.get(n, "1")) for n, v in objectives.items())
                    if objectives else "") + ".")
    robust = summary.get("robust")
    if robust:
        lines.append(f"Closed-form robust solve: {robust.get('status')}.")
    ending = summary.get("robust_ending")
    chance = _chance_text(ending) if ending else None
    if chance:
        lines.append(chance)
    step = summary.get("simulated_design")
    if step:
        lines.append(_step_text(step))
    return lines
