#!/usr/bin/env python3
"""BENCHMARKS.md from the raw outputs of `benches/scripts/benchmarks.sh`.

    benchmarks.py render SECTION RAW     # RAW/SECTION/* -> RAW/SECTION/section.md
    benchmarks.py assemble OUT RAW       # header + every section -> OUT

`assemble` takes each section from RAW/SECTION/section.md when this run rendered it
(listed in RAW/sections) and otherwise keeps it, markers included, from the existing OUT.
A section is delimited by `<!-- section: NAME -->` and `<!-- end section: NAME -->`.

Every target of the file is data in TARGETS and the RATIOS below (the issues that
state them: 13 the n-D families, 15 the Python package, 29 certification, 32 speed where
users wait, 34 the traffic manager; the rest are the first release's targets).
"""
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summarize import fmt, rows as criterion_rows  # noqa: E402

# Every section in file order, with the heading of the group it opens (None: same group).
SECTIONS = [
    ("geometry", "Criterion benches"),
    ("engine", None),
    ("graph", None),
    ("families", "Scaling studies (`stmpc scale`)"),
    ("fleet-precompute", None),
    ("tm", None),
    ("online", None),
    ("dimension", "Exact n-D families (`stmpc scale dimension`)"),
    ("certification", "Certification (`stmpc certify`)"),
    ("service", "The service (`stmpc serve`, `loadgen`)"),
    ("python", "The Python package (`benches/python/`)"),
]

MS, US, S = 1e6, 1e3, 1e9  # nanoseconds per unit

# Criterion targets: bench id (regex) -> [(bound in ns, text)]; a bench meets a bound
# when its median is at most the bound.
TARGETS = {
    r"minimal_hrep_2000_tangent/4d/2thr": [(50 * MS, "< 50 ms")],
    r"pre_step_2d_200facets/planar(_prepared)?": [(20 * US, "< 20 µs")],
    r"projection/vehicle1_6d_to_4d_\d+rows": [(20 * MS, "< 20 ms")],
    r"family/grid_N219_planar": [(1 * MS, "≤ 1 ms (issue 32)"), (5 * MS, "< 5 ms")],
    r"family/vehicle1_eq60_product": [(5 * MS, "< 5 ms")],
    r"family/vehicle1_eq60_general_4d": [(50 * MS, "< 50 ms")],
    r"online_step/grid_m1_Dense": [(1 * US, "p50 ≤ 1 µs on random states (issue 32)")],
    r"online_step/vehicle1_m2_Dense": [(1 * US, "p50 ≤ 1 µs on random states (issue 32)"),
                                       (3 * US, "< 3 µs")],
    r"nd_family/chain3_N50_minkowski": [(1 * S, "≤ 1 s (issue 13)")],
    r"nd_family/generator4_N30_minkowski": [(2 * S, "≤ 2 s (issue 13)")],
    r"online_nd/.*_step": [(20 * US, "≤ 20 µs at n = 6, m = 3 (issue 13)")],
    r"tm_step/.*/1000": [(5 * MS, "< 5 ms")],
    r"tm_step/.*/10000": [(50 * MS, "≤ 50 ms (issue 34)"), (80 * MS, "< 80 ms")],
}

# Same-run baselines: (numerator bench, denominator bench, what the ratio says, target ≥).
RATIOS = [
    ("minimal_hrep_2000_tangent/4d/1thr", "minimal_hrep_2000_tangent/4d/2thr",
     "speed-up of 2 threads over 1 (4-D)", 1.6),
    ("minimal_hrep_2000_tangent/2d/1thr", "minimal_hrep_2000_tangent/2d/2thr",
     "speed-up of 2 threads over 1 (2-D)", None),
    ("lp/clarabel/n4_m200", "lp/simplex/n4_m200", "dense simplex over clarabel, 200 rows", None),
    ("lp/microlp/n4_m200", "lp/simplex/n4_m200", "dense simplex over microlp, 200 rows", None),
    ("pontryagin/4d_80facets_hpolytope_lp", "pontryagin/4d_80facets_box",
     "box support over support LPs", None),
    ("projection/vehicle1_6d_fm_to_2d", "projection/vehicle1_6d_shadow_to_2d",
     "shadow projection over Fourier–Motzkin", None),
    ("planar_vs_general/minimize_200_general", "planar_vs_general/minimize_200_planar",
     "2-D minimize over the general LP path", None),
    ("planar_vs_general/vertices_200_double_description", "planar_vs_general/vertices_200_planar",
     "2-D vertices over double description", None),
    ("planar_vs_general/minkowski_200_lifted", "planar_vs_general/minkowski_200_planar",
     "2-D Minkowski sum over the lifted path", None),
    ("family/grid_N219_lifted_baseline", "family/grid_N219_planar",
     "planar grid family over the lifted path", None),
    ("family/vehicle1_eq60_general_4d", "family/vehicle1_eq60_product",
     "product vehicle family over the general 4-D path", None),
    ("pre_step_2d_200facets/lifted_baseline", "pre_step_2d_200facets/planar",
     "planar Pre step over the lifted step", None),
    ("online_step/grid_m1_Clarabel", "online_step/grid_m1_Dense",
     "dense QP over clarabel, grid", 20.0),
    ("online_step/vehicle1_m2_Clarabel", "online_step/vehicle1_m2_Dense",
     "dense QP over clarabel, vehicle", 20.0),
    ("tm_step/exact/10000", "tm_step/greedy/10000", "greedy P1–P3 over the exact rule, S = 10,000",
     None),
    ("tm_step/fair/10000", "tm_step/exact/10000", "the fair rule over the thesis's (exact), S = 10,000",
     None),
]

GROUP_TEXT = {
    "lp": "LPs of set operations, three backends on the same LPs.",
    "minimal_hrep_2000_tangent": "Redundancy removal of 2,000 tangent half-spaces, 1 and 2 rayon threads.",
    "pontryagin": "Pontryagin difference P ⊖ D.",
    "projection": "Projection of the 6-D vehicle lifted set.",
    "planar_vs_general": "The exact 2-D kernels against the general path on the same 200-facet inputs.",
    "family": "Whole families (grid N = 219 requested, converges at 198; vehicle to eq. (60)).",
    "pre_step_2d_200facets": "One 2-D one-step set on a 200-facet input.",
    "mrpi": "Outer mRPI terminal sets.",
    "online_step": "One on-line decision at states drawn in the top set, dense QP and clarabel.",
    "nd_family": "Exact n-D families on the Minkowski path.",
    "online_nd": "On-line step with ~2,000-facet sets at n = 6, m = 3 (quad6).",
    "tm_step": "One traffic-manager step on random fleets: the thesis's rule with the exact selection and with greedy P1–P3, and the fair rule (exact selection).",
    "narrow_phase_1000_pairs": "The exact conflict test on 1,000 pairs of k-gons against parry2d's f32 distance.",
}


def met(ok):
    return "yes" if ok else "**no**"


def table(header, body):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in body]
    return out


def target_cell(bench, median):
    cells = []
    for pat, bounds in TARGETS.items():
        if re.fullmatch(pat, bench):
            cells += [f"{text}: {met(median <= bound)}" for bound, text in bounds]
    return "; ".join(cells) or "—"


def render_criterion(raw):
    rs = criterion_rows(os.path.join(raw, "criterion"))
    if not rs:
        return ["No criterion results (the bench failed: see the run's log)."]
    by = {b: m for b, m, _, _ in rs}
    out = []
    for g in sorted({b.split("/")[0] for b, *_ in rs}):
        out += [f"**`{g}`**: {GROUP_TEXT.get(g, '')}", ""]
        out += table(["bench", "median", "min – max", "target"],
                     [(f"`{b}`", fmt(m), f"{fmt(lo)} – {fmt(hi)}", target_cell(b, m))
                      for b, m, lo, hi in rs if b.split("/")[0] == g])
        base = [r for r in RATIOS if r[0].split("/")[0] == g and r[0] in by and r[1] in by]
        if base:
            out += ["", "Same-run baselines:", ""]
            out += table(["ratio", "medians", "value", "target"],
                         [(what, f"`{a}` / `{b}`", f"{by[a] / by[b]:.2f}×",
                           f"≥ {t}×: {met(by[a] / by[b] >= t)}" if t else "—")
                          for a, b, what, t in base])
        out.append("")
    return out


def load(raw, name):
    with open(os.path.join(raw, name)) as f:
        return json.load(f)


def render_families(raw):
    out = []
    for name, what in (("families.json", "the thesis's X"), ("families_x20.json", "X widened 20× (`--x-scale 20`)")):
        if not os.path.exists(os.path.join(raw, name)):
            continue
        fam = load(raw, name)["families"]
        out += [f"Grid family, {what}:", ""]
        out += table(["N asked", "N reached", "median", "min – max", "facets (all sets)", "µs per facet", "bytes"],
                     [(p["n_target"], p["n"], f"{p['median_ms']:.3g} ms",
                       f"{p['range_ms']['min']:.3g} – {p['range_ms']['max']:.3g} ms", f"{p['facets']:,}",
                       f"{1e3 * p['median_ms'] / p['facets']:.3f}", f"{p['bytes']:,}") for p in fam])
        out.append("")
    fam = load(raw, "families.json")["families"]
    top = max(fam, key=lambda p: p["n"])
    per = [1e3 * p["median_ms"] / p["facets"] for p in fam]
    x20 = os.path.join(raw, "families_x20.json")
    if os.path.exists(x20):
        per += [1e3 * p["median_ms"] / p["facets"] for p in load(raw, "families_x20.json")["families"]]
    out += [f"Targets: the grid family (N = {top['n']}) < 5 ms: {top['median_ms']:.3g} ms, "
            f"{met(top['median_ms'] < 5)}; time linear in N × facets: {min(per):.3f}–{max(per):.3f} µs "
            f"per facet over every N ({met(max(per) <= 2 * min(per))}, within 2× of each other)."]
    return out


def render_fleet(raw):
    p = load(raw, "fleet.json")["fleet_precompute"]
    out = [f"{p['vehicles']:,} vehicles in {p['classes']} classes (cache hit rate "
           f"{100 * p['cache_hit_rate']:.0f} %):", ""]
    rows = [(f"in-process, {t['threads']} thread{'s' if t['threads'] > 1 else ''}", f"{t['median_s']:.3f} s",
             f"{t['range_s']['min']:.3f} – {t['range_s']['max']:.3f} s") for t in p["threads"]]
    sv = p.get("served")
    if sv:
        rows += [("through the server, cold", f"{sv['cold_s']:.3f} s", "one run"),
                 ("through the server, warm (all cached)", f"{sv['warm_s']:.3f} s", "one run"),
                 ("of which the service's part", f"{sv['warm_service_s']:.3f} s", ""),
                 ("of which preparing the designs here", f"{sv['warm_prepare_s']:.3f} s", "")]
    out += table(["", "median", "min – max"], rows)
    t = [f"Targets: speed-up on 2 threads ≥ 1.8×: {p['speedup']:.2f}×, {met(p['speedup'] >= 1.8)}"]
    if sv:
        t.append(f"cold through the server ≤ 1.5× in-process: {sv['cold_over_in_process']:.2f}×, "
                 f"{met(sv['cold_over_in_process'] <= 1.5)}")
        t.append(f"the service's part of a warm fleet ≤ 50 ms: {1e3 * sv['warm_service_s']:.0f} ms, "
                 f"{met(sv['warm_service_s'] <= 0.05)}")
    return out + ["", "; ".join(t) + "."]


def render_tm(raw):
    data = load(raw, "tm.json")
    tm = data["tm"]
    bound = {1000: 5.0, 10000: 50.0}
    out = ["Decision time (the decision only; both rules on the same reports each step, the fleet "
           "running under the fair rule):", ""]
    out += table(["S", "fair rule: median", "max", "thesis's rule: median", "max", "narrow-phase tests",
                  "requesters", "thesis's LP count", "target (fair rule, median)"],
                 [(f"{p['vehicles']:,}", f"{p['step_ms']['median']:.3g} ms", f"{p['step_ms']['max']:.3g} ms",
                   f"{p['thesis_rule_step_ms']['median']:.3g} ms", f"{p['thesis_rule_step_ms']['max']:.3g} ms",
                    f"{p['narrow_tests']:,.0f}", f"{p['requesters']:,.0f}", f"{p['seed_lp_count']:,.0f}",
                   f"≤ {bound[p['vehicles']]:g} ms: {met(p['step_ms']['median'] <= bound[p['vehicles']])}"
                   if p["vehicles"] in bound else "—") for p in tm])
    out += ["", "Targets: < 5 ms at S = 1,000; ≤ 50 ms at S = 10,000 (issue 34; < 80 ms before it). "
            "The largest decision time came at step "
            + "; ".join(f"{p['step_ms']['max_at_step']} (fair) and {p['thesis_rule_step_ms']['max_at_step']} "
                        f"(thesis's) for S = {p['vehicles']:,}" for p in tm)
            + "; at step 0 every vehicle requests at once."]
    waiting = data.get("tm_waiting")
    if not waiting:
        return out
    steps = waiting[0]["steps"]
    out += ["", f"Waiting (`stmpc fleet --random S --classes K --rng-seed N --steps {steps}`, each fleet "
            "under both rules with the same classes, waypoints and disturbances; the longest wait is a "
            "vehicle's longest run of consecutive stopped steps as a requester; throughput counts the "
            "vehicles' own waypoints, not inserted detours; the figure is `tm_waiting.svg`):", ""]
    rows, verdicts = [], []
    for p in waiting:
        f = p["fleet"]
        by = {r["rule"]: r for r in p["rules"]}
        for name in ("fair", "seed"):
            r = by[name]
            q = r["longest_wait_steps"]
            tp = r["waypoints_per_step"]
            if name == "fair":
                checks = [("longest wait ≤ 50", q["max"] <= 50),
                          ("wait-cycle steps ≤ 5 %", r["wait_cycle_fraction"] <= 0.05),
                          ("median throughput ≥ the thesis's rule's",
                           tp["median"] >= by["seed"]["waypoints_per_step"]["median"])]
                cell = "; ".join(f"{t}: {met(ok)}" for t, ok in checks)
                verdicts += [ok for _, ok in checks]
            else:
                cell = "the thesis's rule (baseline)"
            rows.append((f"{f['vehicles']:,} ({f['classes']} classes, seed {f['rng_seed']})",
                         "fair" if name == "fair" else "thesis's (`seed`)",
                         f"{q['p50']} / {q['p99']} / {q['max']}", r["vehicles_waiting_over_50_steps"],
                         f"{r['wait_cycle_steps']} ({100 * r['wait_cycle_fraction']:.1f} %)",
                         f"{tp['median']:.3f} / {tp['min']:.3f}", f"{r['detours_taken']:,}",
                         f"{r['assumption_breaks']:,}",
                         "—" if r["min_distance"] is None else f"{r['min_distance']:.3f} m", cell))
    out += table(["vehicles", "rule", "longest wait p50 / p99 / max [steps]", "vehicles waiting > 50 steps",
                  f"steps with a wait-for cycle (of {steps})", "waypoints per vehicle per step, median / min",
                  "detours", "assumption breaks", "min distance", "targets"], rows)
    return out + ["", "Targets (issue 34): under the fair rule no vehicle waits more than 50 consecutive "
                  "steps, at most 5 % of the steps have a wait-for cycle, and the median throughput is not "
                  f"below the thesis's rule's, for 60, 200 and 1,000 vehicles: {met(all(verdicts))}. "
                  "Minimum distances are not computed above 500 vehicles (—)."]


def render_online(raw):
    on = load(raw, "online.json")["online"]
    p50 = {1: 1.0, 2: 3.0}
    out = table(["controller", "steps", "p50", "p99", "max", "target"],
                [(f"{p['system']} (m = {p['m']})", f"{p['steps']:,}", f"{p['micros']['p50']:.2f} µs",
                  f"{p['micros']['p99']:.2f} µs", f"{p['micros']['max']:.1f} µs",
                  f"p50 < {p50[p['m']]:g} µs: {met(p['micros']['p50'] < p50[p['m']])}; "
                  f"p99 < 10 µs: {met(p['micros']['p99'] < 10)}") for p in on])
    return out + ["", "States drawn uniformly from each controller's domain; the timer's own cost "
                  "(two `Instant::now()`) is included; the maxima are scheduler preemptions. "
                  "Targets: p50 < 1 µs (grid), < 3 µs (vehicle), p99 < 10 µs."]


# issue 13's family targets: system -> (steps, seconds, facet budget or None, text)
ND_TARGETS = {
    "chain3": (50, 1.0, "50 exact steps ≤ 1 s"),
    "generator4": (30, 2.0, "30 steps (or converged) ≤ 2 s"),
    "vehicle4_coupled": (30, 2.0, "30 exact steps ≤ 2 s"),
    "random5_m2": (20, 10.0, "20 steps ≤ 10 s under 2,000 facets"),
    "quad6": (15, 30.0, "15 steps ≤ 30 s under 2,000 facets"),
}


def render_dimension(raw):
    d = load(raw, "dimension.json")["dimension"]
    runs = d["runs"]
    out = ["Each system designed with LQR Q = I, R = I and the automatic T⁰; its family on the "
           "Minkowski path under the time budget, the lifted path from the same T⁰ beside it for "
           "n ≤ 4, the n ≥ 5 systems under a 2,000-facet budget (certified inner approximations).", ""]
    body = []
    for r in runs:
        last = r["sets"][-1]["facets"] if r["sets"] else 0
        inner = r.get("inner") or []
        ratio = (f"{min(a['volume_ratio'] for a in inner):.2f}–{max(a['volume_ratio'] for a in inner):.2f}"
                 if inner else "—")
        tgt = "—"
        if r["method"] == "minkowski" and r["system"] in ND_TARGETS:
            steps, secs, text = ND_TARGETS[r["system"]]
            done = r["steps"] >= steps or r["status"].startswith("converged")
            tgt = f"{text}: {met(done and r['total_s'] <= secs)}"
        body.append((f"`{r['system']}`", f"{r['n']}, {r['m']}", r["method_used"] or r["method"],
                     f"{r['terminal']}, {r['terminal_facets']}", r["steps"], r["status"],
                     f"{r['total_s']:.3g} s", f"{r['median_step_s']:.3g} s", f"{last:,}",
                     len(inner) or "—", ratio, tgt))
    out += table(["system", "n, m", "path", "T⁰, facets", "N", "status", "time", "median step",
                  "facets of Tᴺ", "inner sets", "volume ratios", "target (issue 13)"], body)
    comp = d.get("comparisons") or []
    if comp:
        out += ["", "The Minkowski path against the lifted path over the steps both did:", ""]
        out += table(["system", "N (Minkowski, lifted)", "common steps", "Minkowski", "lifted", "speed-up",
                      "facet difference"],
                     [(f"`{c['system']}`", f"{c['minkowski_steps']}, {c['lifted_steps']}", c["common_steps"],
                       f"{c['minkowski_s']:.3g} s", f"{c['lifted_s']:.3g} s",
                       f"{c['speedup']:.1f}×" if c["common_steps"] else "—", c["facet_difference"])
                      for c in comp])
    out += ["", f"The whole study: {d['total_s']:.0f} s.", "",
            "Targets (issue 13): the last column of the first table; the lifted path is the same-run "
            "baseline of the second. `vehicle4_coupled`'s exact sets grow past 5,000 facets by T³, so "
            "its 30 steps are also timed under a 500-facet budget in the certification section "
            "(`vehicle4_coupled.toml`)."]
    return out


def render_certification(raw):
    lines = open(os.path.join(raw, "certification.txt")).read().splitlines()
    tab = [ln for ln in lines if ln.startswith("|")]
    out = ["Whole-process wall times (`/usr/bin/time`, 10 ms resolution) of `stmpc family --scenario S` "
           "(design) and `stmpc certify` on its output, and the checks alone (`checks`: the "
           "certificate's own clock, 1 ms resolution, as `stmpc certify` prints it); design, `fast` "
           "and `checks` are medians, `lp` (the reference) and `exact` one run each. `gridm` and "
           "`chain3m` are `grid.toml` and `chain3.toml` "
           "with `[family] disturbance_margin = 1e-6`; `vehicle4_coupled` is the shipped scenario "
           "(facet budget 500).", ""] + tab
    cells = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[2:-1]] for r in tab[2:]}
    sec = lambda c: float(c.split()[0]) if c and c[0].isdigit() else None  # noqa: E731
    t = []
    if "grid" in cells:
        f = sec(cells["grid"][1])
        t.append(f"the grid certified in ≤ 50 ms as a whole process: {f:.2f} s, {met(f <= 0.05)}")
        k = sec(cells["grid"][2])
        if k is not None:
            t.append(f"its checks in ≤ 20 ms: {1000 * k:.0f} ms, {met(k <= 0.02)}")
        e = sec(cells["grid"][5])
        if e is not None:
            t.append(f"the grid exactly in ≤ 1 s: {e:.2f} s, {met(e <= 1.0)}")
    slow = [k for k, c in cells.items() if float(c[3]) > 1.0]
    t.append("every family certified no slower than designed: "
             + (met(True) if not slow else f"**no** ({', '.join(slow)})"))
    ex = {k: sec(c[5]) for k, c in cells.items() if k in ("generator4", "chain3", "vehicle4_coupled")}
    if all(v is not None for v in ex.values()) and ex:
        t.append("the 4-D families exactly in ≤ 30 s each: "
                 + met(all(v <= 30 for v in ex.values())))
    if "vehicle4_coupled" in cells:
        v = sec(cells["vehicle4_coupled"][1])
        d = sec(cells["vehicle4_coupled"][0])
        t.append(f"the budgeted coupled 4-D vehicle certified in ≤ 1 s: {v:.2f} s, {met(v <= 1.0)}")
        t.append(f"its 30 steps designed in ≤ 2 s (issue 13, whole process): {d:.2f} s, {met(d <= 2.0)}")
    return out + ["", "Targets (issue 29): " + "; ".join(t) + "."]


LOOKUP = re.compile(r"^(.*?), (npz|json), (.*?): (\d+) requests: p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, "
                    r"max ([0-9.]+) ms, ([0-9]+) requests/s")


def render_service(raw):
    look = open(os.path.join(raw, "lookup.txt")).read().splitlines()
    out = ["Cached lookups by hash, each client on its own keep-alive connection; the server (2 "
           "runtime threads, 2 workers, a fresh database) and the clients share the 2 cores. "
           "The bare axum handler answers the same bytes on a runtime like the server's: the "
           "ceiling of this HTTP stack here.", ""]
    body = []
    for ln in look:
        m = LOOKUP.match(ln)
        if m:
            fam, fmt_, client, n, p50, p99, mx, rps = m.groups()
            p50, p99 = float(p50), float(p99)
            tgt = f"{met(p50 <= 1.0)} / {met(p99 <= 5.0)}" if "bare" not in client else "—"
            body.append((fam, fmt_, client, n, f"{p50:.2f} ms", f"{p99:.2f} ms", f"{float(mx):.1f} ms",
                         f"{int(rps):,}", tgt))
    out += table(["family", "format", "client", "requests", "p50", "p99", "max", "requests/s",
                  "target p50 ≤ 1 ms / p99 ≤ 5 ms"], body)
    extra = [ln for ln in look if ln.startswith("64 bytes")]
    if extra:
        out += ["", "The bare handler with a 64-byte answer: " + extra[0].split(": ", 1)[1] + "."]
    mixed = open(os.path.join(raw, "mixed.txt")).read().splitlines()
    head = [ln for ln in mixed if ln.startswith("mixed:")]
    out += ["", "Mixed load: fetches by hash (npz, JSON), submissions of stored and of new designs, "
            "status polls, cancels, invalid requests and metrics from each client; "
            + (head[0].removeprefix("mixed: ") if head else "no summary line (the run failed)") + ".", ""]
    tab = [ln for ln in mixed if ln.startswith("|")]
    out += tab
    p99 = []
    for r in tab[2:]:
        c = [x.strip() for x in r.split("|")[1:-1]]
        p99.append((c[0], float(c[4])))
    five = [ln for ln in mixed if ln.startswith("stmpc_http_5xx_total")]
    rss = [ln for ln in mixed if "peak RSS" in ln]
    out += ["", "; ".join(x for x in (five[0] if five else "", rss[0] if rss else "") if x) + "."]
    worst = max(p99, key=lambda x: x[1]) if p99 else ("—", float("nan"))
    out += ["", f"Targets: cached lookups p50 ≤ 1 ms and p99 ≤ 5 ms (last column); under the mixed "
            f"load every route's p99 ≤ 50 ms (issue 32): worst {worst[0]} {worst[1]:.1f} ms, "
            f"{met(worst[1] <= 50)}; no 5xx: {met(bool(five) and five[0].split()[-1] == '0')}."]
    return out


def render_dask(raw):
    """The Dask table: heavy classes in one process against a two-worker cluster."""
    out = ["", "Classes that take about a second each (`bench_dask.py`: coupled 4-D vehicles, facet budget 500, "
           "30 steps; drag, coupling and input limit vary by class), designed one after the other in this "
           "process (each design on both cores) and on a two-worker `LocalCluster` (one core each), "
           "families compared row for row:", ""]
    path = os.path.join(raw, "bench_dask.txt")
    if not os.path.exists(path):
        why = os.path.join(raw, "dask_skipped.txt")
        return out + ["Not run: " + (open(why).read().strip() if os.path.exists(why) else "no output") + "."]
    txt = open(path).read()
    m = re.search(r"classes: (\d+) .*?, (\d+) sets in all; one class ([0-9.]+)-([0-9.]+) s", txt)
    t1 = re.search(r"in this process: ([0-9.]+) s", txt)
    t2 = re.search(r"on (\d+) Dask workers: ([0-9.]+) s", txt)
    eq = re.search(r"families equal: (\w+)", txt)
    if not (m and t1 and t2 and eq):
        return out + ["The output of bench_dask.py was not recognised (see the raw output)."]
    speed = float(t1.group(1)) / float(t2.group(2))
    out += table(["classes", "sets", "one class (this process)", "one process", f"{t2.group(1)} Dask workers",
                  "speed-up", "families equal", "target (issue 32)"],
                 [(m.group(1), m.group(2), f"{m.group(3)}–{m.group(4)} s", f"{t1.group(1)} s", f"{t2.group(2)} s",
                   f"{speed:.2f}×", eq.group(1), f"≥ 1.7×: {met(speed >= 1.7)}")])
    return out + ["", "The cluster pays when each class takes a second or more: a class's own parallel parts "
                  "keep two cores busy less well than two classes side by side. For classes of milliseconds "
                  "(the fleet example's 2-D classes) one process is faster: a task's scheduling and transfer "
                  "cost more than the design."]


def render_python(raw):
    path = os.path.join(raw, "bench_stmpc.txt")
    if not os.path.exists(path):
        why = open(os.path.join(raw, "skipped.txt")).read().strip() if os.path.exists(
            os.path.join(raw, "skipped.txt")) else "not run"
        return [f"Not measured in this run: {why}.", "",
                "Targets (issue 15): `controller.step(x)` p50 ≤ 3 µs; `step_many` ≥ 2 M steps/s on 2 cores; "
                "`design(...)` of the grid family within 10 % of Rust."]
    txt = open(path).read()
    rows_ = []
    m = re.search(r"Python ([0-9.]+) ms, Rust ([0-9.]+) ms, ratio ([0-9.]+)", txt)
    if m:
        r = float(m.group(3))
        rows_.append(("`design(...)`, grid family, against Rust", f"{m.group(1)} ms / {m.group(2)} ms = {r:.3f}",
                      f"within 10 %: {met(r <= 1.1)}"))
    m = re.search(r"step \(grid, x = \(150, 0\), QP mode\): p50 ([0-9.]+) µs, p99 ([0-9.]+) µs", txt)
    if m:
        rows_.append(("`controller.step(x)`, grid, QP mode", f"p50 {m.group(1)} µs, p99 {m.group(2)} µs",
                      f"p50 ≤ 3 µs: {met(float(m.group(1)) <= 3)}"))
    m = re.search(r"step \(grid, x = 0, terminal mode\): p50 ([0-9.]+) µs", txt)
    if m:
        rows_.append(("`controller.step(x)`, grid, in T⁰", f"p50 {m.group(1)} µs", "—"))
    m = re.search(r"step_many: (\d+) states in ([0-9.]+) s = ([0-9.]+) M steps/s on (\d+) cores", txt)
    if m:
        rows_.append((f"`step_many`, {int(m.group(1)):,} states, {m.group(4)} cores",
                      f"{m.group(3)} M steps/s ({m.group(2)} s)", f"≥ 2 M/s: {met(float(m.group(3)) >= 2)}"))
    out = table(["benchmark", "measured", "target (issue 15)"], rows_)
    out += render_dask(raw)
    cmp_ = os.path.join(raw, "compare_sets.txt")
    out += ["", "The grid family through other Python set libraries (each set compared with stmpc's by "
            "support functions in 256 directions):", ""]
    if os.path.exists(cmp_):
        body, ours = [], None
        for ln in open(cmp_).read().splitlines():
            m = re.match(r"stmpc: (\d+) sets in ([0-9.]+) ms", ln)
            if m:
                ours = float(m.group(2))
                continue
            m = re.match(r"(.+?): (\d+) sets in ([0-9.]+) s; (\d+)/\d+ equal .*worst relative gap ([0-9.e+-]+); "
                         r"vertices of the last set (\d+) \(stmpc (\d+)\)", ln)
            if m:
                name, n, t, eq, gap, v, w = m.groups()
                body.append((name, n, f"{float(t):.3g} s", f"{ours:.3g} ms",
                             f"{1e3 * float(t) / ours:,.0f}×", f"{eq} of {n}", gap, f"{v} ({w})"))
            elif ": failed:" in ln:
                body.append((ln.split(":")[0], "—", "failed", "", "", "", ln.split("failed: ", 1)[1], ""))
        out += table(["library", "sets", "time", "stmpc, same sets", "ratio", "equal to stmpc's sets",
                      "worst support gap", "vertices of the last set (stmpc)"], body)
        out += ["", "Target: none stated; the libraries are the baseline for stmpc's sets and times "
                "(pypoman's polygon projection stops refining early, so its sets are inner approximations)."]
    else:
        out.append("Not run: " + open(os.path.join(raw, "compare_skipped.txt")).read().strip() + ".")
    return out


RENDER = {"geometry": render_criterion, "engine": render_criterion, "graph": render_criterion,
          "families": render_families, "fleet-precompute": render_fleet, "tm": render_tm,
          "online": render_online, "dimension": render_dimension,
          "certification": render_certification, "service": render_service, "python": render_python}

TITLE = {"geometry": "Geometry (`--bench geometry`)", "engine": "Engine (`--bench engine`)",
         "graph": "Traffic manager (`--bench graph`)", "families": "Families (`scale families`)",
         "fleet-precompute": "Fleet precompute (`scale fleet-precompute --served`)",
         "tm": "Traffic manager (`scale tm`)", "online": "On-line latency (`scale online`)",
         "dimension": "The n-D benchmark systems", "certification": "Certify against design",
         "service": "Load", "python": "From Python"}


def meta(raw):
    m = {}
    for ln in open(os.path.join(raw, "meta")):
        k, _, v = ln.rstrip("\n").partition("=")
        m[k] = v
    return m


def render(section, raw):
    d = os.path.join(raw, section)
    m = meta(d)
    cmds = open(os.path.join(d, "commands")).read().strip().splitlines()
    out = [f"<!-- section: {section} -->", f"### {TITLE[section]}", "",
           f"Measured {m['date']}, commit {m['commit']}, {m['mode']} mode, {float(m['seconds']):.0f} s, "
           f"load average {m['load_start']} at the start and {m['load_end']} at the end.", "",
           "```sh"] + cmds + ["```", ""]
    if m.get("status", "0") != "0":
        out += [f"The run failed (exit status {m['status']}); the log is in `{d}/log`.", ""]
    try:
        out += RENDER[section](d)
    except Exception as e:  # a failed run says so in its section instead of ending the file
        out += [f"No table: the outputs could not be read ({type(e).__name__}: {e})."]
    while out and out[-1] == "":
        out.pop()
    out.append(f"<!-- end section: {section} -->")
    with open(os.path.join(d, "section.md"), "w") as f:
        f.write("\n".join(out) + "\n")


def existing_sections(path):
    if not os.path.exists(path):
        return {}
    text = open(path).read()
    return {m.group(1): m.group(0) for m in
            re.finditer(r"<!-- section: ([\w-]+) -->\n.*?<!-- end section: \1 -->", text, re.S)}


def assemble(outpath, raw):
    h = meta(os.path.join(raw, "header"))
    ran = open(os.path.join(raw, "sections")).read().split()
    old = existing_sections(outpath)
    out = ["# Benchmarks", "", "<!-- section: header -->",
           "Generated by `benches/scripts/benchmarks.sh` (do not edit by hand: run "
           "`flock /tmp/stmpc-build.lock benches/scripts/benchmarks.sh`, or with `--only SECTION[,SECTION]` "
           "to measure some sections again and keep the others). Every table has its target beside it; "
           "medians are the numbers to compare, ranges show the noise of a shared machine.", "",
           "| | |", "|---|---|",
           f"| Machine | {h['nproc']} cores (`nproc`), {h['cpu']}, {h['memory']} |",
           f"| Rust | {h['rustc']}, release profile |",
           f"| Commit | {h['commit']} (the last generation's; each section names its own) |",
           f"| Date | {h['date']} (this file's last generation) |",
           f"| Mode | {h['mode']} |",
           f"| Sections measured in the last generation | {', '.join(ran)} ({h['seconds']} s in all) |",
           "", "Each section names its own command, date, commit and load average.",
           "<!-- end section: header -->", ""]
    for name, group in SECTIONS:
        if group:
            out += [f"## {group}", ""]
        p = os.path.join(raw, name, "section.md")
        if name in ran and os.path.exists(p):
            out += [open(p).read().rstrip("\n"), ""]
        elif name in old:
            out += [old[name], ""]
        else:
            out += [f"<!-- section: {name} -->", f"### {TITLE[name]}", "",
                    "Not measured yet: run `benches/scripts/benchmarks.sh --only " + name + "`.", "",
                    "Target: see `benches/tools/benchmarks.py`.", f"<!-- end section: {name} -->", ""]
    out += ["## Profiling", "",
            "Not part of the generated numbers: `perf record --call-graph dwarf <binary>` on a bench "
            "binary (`target/release/deps/engine-*` with `--bench --profile-time 3 FILTER`) or on "
            "`target/release/stmpc`, then `perf report`.", ""]
    with open(outpath, "w") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    if sys.argv[1] == "render":
        render(sys.argv[2], sys.argv[3])
    elif sys.argv[1] == "assemble":
        assemble(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
