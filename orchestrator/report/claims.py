"""The paper's claims against the numbers of one study (issue 8, the claims table).

Each row: the claim (where the paper makes it), the criterion applied here (stated, fixed
before looking at the numbers), the number measured in this study, whether it holds, and why
where it does not.  Every number comes from the study's ``summary.json`` files (and, for the
force attribution, its time series and the harmonic-balance transfer); nothing is a constant.
A point whose phase did not pass the steady-state test is flagged in the row.
"""

from __future__ import annotations

from dataclasses import dataclass

from .attribution import Attribution
from .loader import Phase, Study

#: stations of the paper's Figs. 6-8 ("all fuselage locations considered")
FIGURE_STATIONS: tuple[str, ...] = ("rearcabin", "pilot", "midcabin", "cg", "actbase2",
                                    "actbase3", "acttip2", "acttip3")
#: stations the nine-channel controllers regulate
CABIN: tuple[str, ...] = ("pilot", "midcabin", "rearcabin")
#: "virtually unchanged" / "not substantially higher": relative change at most
UNCHANGED = 0.20
#: tip response "virtually unchanged": change at most this fraction of the baseline p-p
TIP_UNCHANGED = 0.05
#: "substantially smaller": IMP / ACSR total force at most
SMALLER = 0.8
#: "small" actuator displacement [m]
SMALL_STROKE = 1e-3
#: "small" power: total at most 1 % of the BO-105's installed power (2 x 313 kW) [W]
SMALL_POWER = 0.01 * 2 * 313e3
#: "mild" sensor-station sensitivity: relative difference of total force / power at most
MILD = 0.25
#: actuator force limit of the controller FMUs [N]
FORCE_LIMIT = 20e3


@dataclass
class Claim:
    """One row of the claims table."""

    claim: str
    where: str
    criterion: str
    measured: str
    holds: str          # "yes", "no", "n/a" (not measurable from this study)
    why: str = ""


def _flag(phases: list[Phase]) -> str:
    bad = sorted({f"{p.controller} mu={p.mu:g}" if p.controller != "none" else
                  f"baseline mu={p.mu:g}" for p in phases if not p.converged})
    return f" [not converged: {', '.join(bad)}]" if bad else ""


def _worst(phases: list[Phase], stations, axes=("x", "y", "z")):
    best = None
    for p in phases:
        for st in stations:
            for ax in axes:
                v = p.block["accel_nbrev_g"][st][ax]
                if best is None or v > best[0]:
                    best = (v, st, ax, p)
    return best


def _num(value) -> str:
    return "n/a" if value is None else f"{float(value):.3g}"


def _na(claim, where, criterion, what) -> Claim:
    return Claim(claim, where, criterion, f"not in this study ({what})", "n/a")


def evaluate(study: Study, blades: int = 4, attribution: list[Attribution] | None = None
             ) -> list[Claim]:
    """The claims table for ``blades``."""
    rows: list[Claim] = []
    base = [p for (mu, nb), p in sorted(study.baselines.items()) if nb == blades]

    def ctrl(label):
        return [p for (mu, nb, c), p in sorted(study.controlled.items())
                if nb == blades and c == label]

    imp, acsr = ctrl("imp"), ctrl("acsr")
    yes = {True: "yes", False: "no"}

    # 1. below 0.05 g everywhere
    c = "IMP reduces the vibration below 0.05 g at all fuselage locations considered"
    w = "abstract, concluding remarks, Figs. 6-8"
    crit = ("max over mu, x/y/z and the Fig. 6-8 stations of the controlled Nb/rev amplitude "
            "< 0.05 g")
    if imp:
        v, st, ax, p = _worst(imp, FIGURE_STATIONS)
        vc, stc, axc, pc = _worst(imp, CABIN)
        vb = _worst(base, FIGURE_STATIONS) if base else None
        meas = (f"{v:.3f} g ({st} {ax}, mu = {p.mu:g}); regulated cabin stations: {vc:.3f} g "
                f"({stc} {axc}, mu = {pc.mu:g})"
                + (f"; baseline max {vb[0]:.3f} g" if vb else "") + _flag(imp))
        why = ""
        if v >= 0.05:
            if vc < 0.05:
                why = (f"the regulated cabin channels meet it; {st} is not regulated: the four "
                       "vertical actuators cannot act on the in-plane hub shears and torque, and "
                       "the isolating platform (acttip) and the hub move more when the cabin "
                       "is held still (DESIGN.md section 5)")
            else:
                att = {a.mu: a for a in (attribution or [])}.get(pc.mu)
                why = f"a regulated channel stays above it too ({stc} {axc} {vc:.3f} g"
                if not pc.converged:
                    why += ", IMP not converged there)"
                elif att is not None:
                    why += (f", IMP converged): nine regulated channels, four actuators; the "
                            f"exact-model least-squares optimum itself leaves "
                            f"{att.exact_residual_g:.3f} g on {att.exact_residual_channel} at "
                            f"mu = {pc.mu:g} (harmonic-balance transfer)")
                else:
                    why += (", IMP converged): nine regulated channels and four actuators "
                            "leave a least-squares residual (run the report with the force "
                            "attribution to quantify it)")
                if st not in CABIN:
                    why += (f"; the worst point, {st}, is not regulated: the isolating platform "
                            "(acttip) and the hub move more when the cabin is held still, and "
                            "the vertical actuators cannot act on in-plane hub shears and torque")
        rows.append(Claim(c, w, crit, meas, yes[v < 0.05], why))
    else:
        rows.append(_na(c, w, crit, "no IMP case"))

    # 2. x below 0.02 g
    c = "with IMP the longitudinal (x) accelerations are below 0.02 g at all locations"
    w = "results, Fig. 6"
    crit = "max over mu and the Fig. 6-8 stations of the controlled x amplitude < 0.02 g"
    if imp:
        v, st, ax, p = _worst(imp, FIGURE_STATIONS, ("x",))
        vc = _worst(imp, CABIN, ("x",))
        meas = f"{v:.3f} g ({st}, mu = {p.mu:g}); cabin {vc[0]:.3f} g ({vc[1]})" + _flag(imp)
        why = "" if v < 0.02 else (
            f"worst at {st}, " + ("an unregulated station (in-plane loads pass the vertical "
                                  "actuators)" if st not in CABIN else "a regulated station"))
        rows.append(Claim(c, w, crit, meas, yes[v < 0.02], why))
    else:
        rows.append(_na(c, w, crit, "no IMP case"))

    # 3. highest baseline levels vertical and lateral
    c = "the highest baseline accelerations are in the vertical and lateral directions"
    w = "results, Figs. 6-8"
    crit = "baseline max of y and of z each above the baseline max of x (Fig. 6-8 stations)"
    if base:
        mx = {a: _worst(base, FIGURE_STATIONS, (a,))[0] for a in ("x", "y", "z")}
        ok = mx["y"] > mx["x"] and mx["z"] > mx["x"]
        meas = (f"x {mx['x']:.3f} g, y {mx['y']:.3f} g, z {mx['z']:.3f} g" + _flag(base))
        rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                          "on this airframe the in-plane hub shears excite the x response as "
                          "much as the vertical loads excite z"))
    else:
        rows.append(_na(c, w, crit, "no baseline"))

    # 4. baseline vertical 0.2-0.38 g at mu = 0.4
    c = "baseline vertical vibration between 0.2 and 0.38 g at mu = 0.4"
    w = "results, Fig. 8"
    crit = "baseline z amplitude at mu = 0.4 of every Fig. 6-8 station within 0.2..0.38 g"
    p04 = [p for p in base if abs(p.mu - 0.4) < 1e-9]
    if p04:
        zs = {st: p04[0].block["accel_nbrev_g"][st]["z"] for st in FIGURE_STATIONS}
        lo, hi = min(zs.values()), max(zs.values())
        ok = lo >= 0.2 and hi <= 0.38
        meas = (f"{lo:.3f} .. {hi:.3f} g ({min(zs, key=zs.get)} .. {max(zs, key=zs.get)})"
                + _flag(p04))
        rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                          "probable cause (not isolated): our airframe is a BO-105-like frame "
                          "built from Table 2 (the paper's geometry is not available), so its "
                          "station responses to the same hub loads differ from the paper's"))
    else:
        rows.append(_na(c, w, crit, "mu = 0.4 not run"))

    # 5/6. hub loads
    for keys, c, w in ((("Fx_N", "Fy_N", "Fz_N"),
                        "hub forces with IMP not substantially higher than the baseline",
                        "results, Fig. 4"),
                       (("Mx_Nm", "My_Nm", "Mz_Nm"),
                        "hub moments with IMP quite similar to the baseline", "results, Fig. 5")):
        crit = (f"max over mu of (controlled - baseline)/baseline <= {UNCHANGED:.0%}"
                if keys[0].startswith("F") else
                f"max over mu of |controlled - baseline|/baseline <= {UNCHANGED:.0%}")
        if imp:
            worst = None
            for p in imp:
                b = study.baselines.get((p.mu, blades))
                if b is None:
                    continue
                for k in keys:
                    ch = (p.block["hub_loads_nbrev"][k] - b.block["hub_loads_nbrev"][k]) / \
                        b.block["hub_loads_nbrev"][k]
                    score = ch if keys[0].startswith("F") else abs(ch)
                    if worst is None or score > worst[0]:
                        worst = (score, ch, k, p.mu)
            if worst is None:
                rows.append(_na(c, w, crit, "no baseline at the IMP advance ratios"))
                continue
            ok = worst[0] <= UNCHANGED
            meas = f"{worst[1]:+.1%} ({worst[2].split('_')[0]}, mu = {worst[3]:g})" + _flag(imp)
            rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                              "probable cause (not isolated in this run): the actuators react "
                              "on the platform under the mast, so holding the cabin still moves "
                              "the platform and the hub (see the acttip accelerations), and the "
                              "hub motion changes the rotor's Nb/rev loads"))
        else:
            rows.append(_na(c, w, crit, "no IMP case"))

    # 7. tip response
    c = "blade tip flap, lag and torsion virtually unchanged by control (airworthiness)"
    w = "results, Fig. 9; concluding remarks"
    crit = (f"max over mu, ACSR and IMP of |change of mean| and |change of peak-to-peak| of "
            f"w/R, v/R, phi <= {TIP_UNCHANGED:.0%} of the baseline peak-to-peak")
    tips = [p for p in imp + acsr if (p.mu, blades) in study.baselines]
    if tips:
        worst = None
        for p in tips:
            b = study.baselines[(p.mu, blades)].block["tip"]
            for k in ("w_over_R", "v_over_R", "phi_rad"):
                pp = b[k]["peak_to_peak"]
                for q in ("mean", "peak_to_peak"):
                    ch = abs(p.block["tip"][k][q] - b[k][q]) / pp
                    if worst is None or ch > worst[0]:
                        worst = (ch, k, q, p)
        ok = worst[0] <= TIP_UNCHANGED
        meas = (f"{worst[0]:.1%} of p-p ({worst[1]} {worst[2]}, {worst[3].controller}, "
                f"mu = {worst[3].mu:g})" + _flag(tips))
        rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                          "probable cause (not isolated): the hub moves more under control "
                          "(see the hub-load rows) and the blades respond to that motion"))
    else:
        rows.append(_na(c, w, crit, "no controlled case"))

    # 8. IMP forces smaller than ACSR's
    c = "IMP needs substantially smaller actuator forces than the earlier ACSR scheme"
    w = "results, Fig. 10; concluding remarks"
    crit = f"sum of the four force amplitudes, IMP / ACSR <= {SMALLER:g} at every mu"
    pairs = [(p, q) for p in imp for q in acsr if q.mu == p.mu]
    if pairs:
        ratios = [(sum(p.block["actuators"]["force_N"]) / sum(q.block["actuators"]["force_N"]),
                   p.mu) for p, q in pairs]
        ok = all(r <= SMALLER for r, _ in ratios)
        meas = ", ".join(f"mu {m:g}: {r:.2f}" for r, m in ratios) + _flag(
            [x for pq in pairs for x in pq])
        why = _attribution_text(attribution)
        if not ok:
            why = ("here both schemes regulate the same channels with the same weights and "
                   "design transfer, so with an exact model they reach the same steady state "
                   "(DESIGN.md section 5); the paper's ACSR [16] was formulated differently. "
                   + why)
        rows.append(Claim(c, w, crit, meas, yes[ok], why))
    else:
        rows.append(_na(c, w, crit, "needs IMP and ACSR at the same mu"))

    # 9. large forces, small displacements
    c = "fairly large control forces accompanied by small actuator displacements"
    w = "results, Figs. 10-11; concluding remarks"
    crit = f"largest controlled stroke amplitude <= {SMALL_STROKE * 1e3:g} mm (IMP and ACSR)"
    both = imp + acsr
    if both:
        smax = max(max(p.block["actuators"]["stroke_m"]) for p in both)
        fmax = max(max(p.block["actuators"]["force_N"]) for p in both)
        ok = smax <= SMALL_STROKE
        meas = (f"stroke {smax * 1e3:.3f} mm, force {fmax:.0f} N ({fmax / 4.4482216:.0f} lbf)"
                + _flag(both))
        rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                          "probable cause: the platform is softly suspended (isolation), so "
                          "the strokes are large for a given force"))
    else:
        rows.append(_na(c, w, crit, "no controlled case"))

    # 10. small power
    c = "the actuator power needed for vibration suppression is small"
    w = "results, Fig. 12; concluding remarks"
    crit = (f"IMP total of Pw_i = F_i Nb Omega W_i <= {SMALL_POWER / 1e3:.1f} kW (1 % of the "
            "BO-105's 2 x 313 kW installed power) at every mu")
    if imp:
        pw = max(p.block["actuators"]["power_total_W"] for p in imp)
        pm = max(abs(p.block["actuators"]["power_mean_total_W"]) for p in imp)
        ok = pw <= SMALL_POWER
        meas = (f"max total Pw {pw:.0f} W; true mean power at most {pm:.0f} W in magnitude"
                + _flag(imp))
        rows.append(Claim(c, w, crit, meas, yes[ok], "" if ok else
                          "follows from the forces and strokes of the rows above"))
    else:
        rows.append(_na(c, w, crit, "no IMP case"))

    # 11. sensor-station sensitivity
    c = ("the control forces and power depend only mildly on where the baseline vibration is "
         "measured")
    w = "results, Figs. 13-14; concluding remarks"
    crit = (f"|mid-cabin - rear-cabin| / mean of the total force and of the total power "
            f"<= {MILD:.0%} at every mu")
    mid, rear = ctrl("imp-midcabin"), ctrl("imp-rearcabin")
    pairs = [(p, q) for p in mid for q in rear if q.mu == p.mu]
    if pairs:
        df = [(abs(sum(p.block["actuators"]["force_N"]) - sum(q.block["actuators"]["force_N"]))
               / (0.5 * (sum(p.block["actuators"]["force_N"])
                         + sum(q.block["actuators"]["force_N"]))), p.mu) for p, q in pairs]
        dp = [(abs(p.block["actuators"]["power_total_W"] - q.block["actuators"]["power_total_W"])
               / max(0.5 * (p.block["actuators"]["power_total_W"]
                            + q.block["actuators"]["power_total_W"]), 1e-300), p.mu)
              for p, q in pairs]
        wf, wp = max(df), max(dp)
        ok = wf[0] <= MILD and wp[0] <= MILD
        meas = (f"force {wf[0]:.0%} (mu = {wf[1]:g}), power {wp[0]:.0%} (mu = {wp[1]:g})"
                + _flag([x for pq in pairs for x in pq]))
        why = ""
        if not ok:
            b = study.baselines.get((wf[1], blades))
            level = "" if b is None else (
                " (baseline at mu = {:g}: mid-cabin {}, rear cabin {} g in x/y/z)".format(
                    wf[1], "/".join(f"{b.block['accel_nbrev_g']['midcabin'][a]:.3f}"
                                    for a in "xyz"),
                    "/".join(f"{b.block['accel_nbrev_g']['rearcabin'][a]:.3f}" for a in "xyz")))
            why = ("each design cancels a different station's three accelerations with four "
                   "actuators (unique only through the control weight R = 1e-3 tr(G^H G)/4); "
                   "the force each needs follows from that station's baseline response and "
                   "its transfer from the actuators" + level)
        rows.append(Claim(c, w, crit, meas, yes[ok], why))
    else:
        rows.append(_na(c, w, crit, "needs the imp-midcabin and imp-rearcabin variants at the "
                    "same mu"))

    # 12. no difficulty
    c = ("the controller encounters no difficulty in reducing the vibration (steady state, "
         "no saturation)")
    w = "results"
    crit = (f"every IMP phase converged and every force amplitude below the "
            f"{FORCE_LIMIT / 1e3:g} kN limit")
    if imp:
        n_conv = sum(p.converged for p in imp)
        fmax = max(max(p.block["actuators"]["force_N"]) for p in imp)
        ok = n_conv == len(imp) and fmax < 0.999 * FORCE_LIMIT
        meas = f"{n_conv} of {len(imp)} converged; max force {fmax:.0f} N" + _flag(imp)
        why = ""
        if not ok:
            parts = []
            for p in imp:
                if not p.converged:
                    st = p.summary.get("steady_state", {}).get("controlled", {})
                    err, ratio = st.get("error_estimate"), st.get("contraction_ratio")
                    parts.append(f"mu = {p.mu:g} stopped at {p.revolutions} revolutions "
                                 f"(--max-revs) with steady-state error estimate "
                                 f"{_num(err)} against the tolerance "
                                 f"{_num(p.summary.get('options', {}).get('steady_rtol'))}, "
                                 f"contraction ratio per revolution {_num(ratio)}")
            if fmax >= 0.999 * FORCE_LIMIT:
                parts.append("forces reach the limit")
            why = "; ".join(parts)
        rows.append(Claim(c, w, crit, meas, yes[ok], why))
    else:
        rows.append(_na(c, w, crit, "no IMP case"))
    return rows


def _attribution_text(rows: list[Attribution] | None) -> str:
    if not rows:
        return ("attribution not computed (needs IMP and ACSR with time series at the same mu; "
                "`acsr report --no-attribution` skips it)")
    parts = []
    for a in rows:
        measured = a.measured_acsr_N - a.measured_imp_N
        mismatch = a.predicted_acsr_N - a.predicted_imp_N
        channels = "0 (same nine channels, W and R)" if a.same_channels else \
            "not zero (different channels or weights)"
        parts.append(
            f"mu {a.mu:g}: ACSR - IMP measured {measured:+.0f} N "
            f"({measured / a.measured_imp_N:+.0%} of IMP's {a.measured_imp_N:.0f} N); "
            f"regulated-channel share {channels}; design-model mismatch (design transfer at "
            f"mu {a.design_mu:g}, {a.design_mismatch:.1%} off the harmonic-balance plant at "
            f"this mu) predicts {mismatch:+.0f} N (IMP {a.predicted_imp_N:.0f} N, ACSR "
            f"{a.predicted_acsr_N:.0f} N; exact model: both {a.exact_N:.0f} N); the rest, "
            f"{measured - mismatch:+.0f} N, is the co-simulation's own: its step error "
            f"(first order, docs/running.md), the held one-step-late command the controllers "
            f"correct with the airframe model's aliasing, and unconverged phases (measured "
            f"change of the regulated channels against the harmonic-balance G u: "
            f"{a.transfer_check:.1%} apart)")
    return "; ".join(parts)
