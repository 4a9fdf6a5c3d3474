//! Text reports of the studies (the `--json` output is the serialised summaries).

/// The fleet study's table.
pub fn print_fleet(r: &crate::studies::traffic::FleetSummary, ts: f64, out: &std::path::Path) {
    println!("scenario {}", r.scenario);
    if let Some(w) = &r.weight_fit {
        println!(
            "LQR weights reproducing K_target (R = I): Q = {:?}  (max gain error {:.1e})",
            w.q.iter()
                .map(|row| row
                    .iter()
                    .map(|v| (v * 100.0).round() / 100.0)
                    .collect::<Vec<_>>())
                .collect::<Vec<_>>(),
            w.gain_error
        );
    }
    // the thesis's N and δ per class, printed for the thesis scenario only
    let seed = [("UV1", 20, 2.56), ("UV2-3", 22, 2.61), ("UV4-5", 23, 3.89)];
    let col = |text: String| {
        if r.thesis_scenario {
            format!(" ({text:>6})")
        } else {
            String::new()
        }
    };
    // the rows put a space before the first column, and the δ mark before the second
    let (first, second) = (
        col("thesis".into()).replace(" (", "  ("),
        col("thesis".into()).replace(" (", "   ("),
    );
    println!("class      N{first}      δ{second}   facets T⁰/Tᴺ   family");
    for c in &r.classes {
        let (sn, sd) = seed
            .iter()
            .find(|s| s.0 == c.name)
            .map_or(("—".to_string(), "—".to_string()), |s| {
                (s.1.to_string(), s.2.to_string())
            });
        println!(
            "{:<8} {:>4} {}  {:>6.3}{}{}   {:>5}/{:<5}   {:>7.2} ms",
            c.name,
            c.n,
            col(sn),
            c.delta,
            if c.delta_computed { "*" } else { " " },
            col(sd),
            c.facets.terminal,
            c.facets.last,
            c.family_ms
        );
    }
    if r.classes.iter().any(|c| c.delta_computed) {
        println!(
            "  * δ computed from the waypoints (the largest step between consecutive waypoints){}",
            if r.thesis_scenario {
                "; the thesis's printed δ is violated by (66)"
            } else {
                ""
            }
        );
    }
    println!("vehicle  class   l(0)  switches  stops  stopped at t [s]");
    for v in &r.vehicles {
        let at: Vec<String> = v
            .stopped_steps
            .iter()
            .take(12)
            .map(|t| format!("{:.1}", *t as f64 * ts))
            .collect();
        let more = if v.stopped_steps.len() > 12 {
            " …"
        } else {
            ""
        };
        println!(
            "UV{:<6} {:<7} {:>4}  {:>8}  {:>5}  {}{more}",
            v.id,
            v.class,
            v.initial_index,
            v.switches,
            v.stops,
            at.join(" ")
        );
    }
    println!(
        "minimum pairwise distance {:.3} m at t = {:.1} s (d_min = {})",
        r.min_distance.value,
        r.min_distance.step as f64 * ts,
        r.d_min
    );
    println!(
        "conflicts removed by the final verification: {}{}",
        r.verification_stops.len(),
        if r.verification_stops.is_empty() {
            String::new()
        } else {
            format!(
                " (step, vehicle position) {}{}",
                r.verification_stops[..r.verification_stops.len().min(8)]
                    .iter()
                    .map(|v| format!("({}, {})", v.step, v.vehicle))
                    .collect::<Vec<_>>()
                    .join(" "),
                if r.verification_stops.len() > 8 {
                    " …"
                } else {
                    ""
                }
            )
        }
    );
    println!(
        "fleet step (TM + local controllers): median {:.1} µs, max {:.1} µs",
        r.step_us.median, r.step_us.max
    );
    print_waiting(&r.waiting);
    if r.waiting.mostly_in_wait_cycles {
        println!(
            "STARVATION: {:.0} % of the steps had a wait-for cycle; {} vehicles waited more than 50 steps in a row",
            100.0 * r.waiting.wait_cycle_fraction,
            r.waiting.vehicles_waiting_over_50_steps.len()
        );
    }
    let figures = if r.vehicles.len() > crate::output::fleet_files::FIGURE_MAX_VEHICLES {
        format!(
            " (no trajectory figures above {} vehicles)",
            crate::output::fleet_files::FIGURE_MAX_VEHICLES
        )
    } else {
        ", fleet_*.svg".to_string()
    };
    println!(
        "wrote {}/fleet_timeseries.csv, fleet_summary.json{figures}",
        out.display()
    );
}

/// One rule's waiting and progress, as lines of the fleet report.
pub fn print_waiting(w: &crate::studies::waiting::WaitingSummary) {
    let q = &w.longest_wait_steps;
    println!(
        "traffic-manager rule {}{}: longest wait per vehicle p50 {} / p99 {} / max {} steps; {} vehicles waited more than 50 steps in a row; steps with a wait-for cycle: {} ({:.1} %)",
        w.tm_rule.name(),
        if w.tm_rule == stmpc_graph::tm::TmRule::Fair {
            format!(" (urgent after {} steps)", w.urgent_after)
        } else {
            String::new()
        },
        q.p50,
        q.p99,
        q.max,
        w.vehicles_waiting_over_50_steps.len(),
        w.wait_cycle_steps,
        100.0 * w.wait_cycle_fraction
    );
    println!(
        "  own waypoints reached per vehicle: median {:.0}, min {:.0} ({:.3} / {:.3} per step); detours {}, grants by precedence {}, yields {}",
        w.waypoints_reached.median,
        w.waypoints_reached.min,
        w.waypoints_per_step.median,
        w.waypoints_per_step.min,
        w.detours_taken,
        w.precedence_grants,
        w.yields
    );
    if w.assumption_breaks > 0 {
        println!(
            "  the bound's assumption failed {} times (an urgent vehicle had no move clear of the others' current regions); first (step, vehicle, blocker): {}",
            w.assumption_breaks,
            w.first_assumption_breaks
                .iter()
                .take(6)
                .map(|b| format!("({}, UV{}, UV{})", b.step, b.vehicle, b.blocker))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    if w.bound_violations > 0 {
        println!(
            "  BOUND VIOLATED at {} steps (a bug in the rule)",
            w.bound_violations
        );
    }
}

/// The footnote that explains the competitor's name wherever it appears.
pub const COMPETITOR_NOTE: &str = "[34]: the competitor, the saturated PD law u = sat(−α(δ − δ*) − βω) of the thesis's reference [34], [α, β] = study.competitor (δ read as study.competitor_reading says)";

/// The single-generator study's table; for the built-in seed scenario
/// (`GridSummary::thesis_scenario`) side by side with the thesis's numbers.
pub fn print_grid(r: &crate::studies::grid::GridSummary, out: &std::path::Path) {
    // seconds, or steps for a system without T_s (crate::studies::grid's module docs)
    let unit = if r.time_in_steps { "steps" } else { "s" };
    let f = |t: Option<f64>| t.map_or("never".to_string(), |v| format!("{v:.1} {unit}"));
    // the thesis's numbers, printed for the thesis scenario only
    let seed = |text: &str| {
        if r.thesis_scenario {
            text.to_string()
        } else {
            String::new()
        }
    };
    let cols = |a: &str, b: &str| seed(&format!("    {a:>9} {b:>9}"));
    println!("scenario {}", r.scenario);
    println!(
        "T⁰: α = {:.4}, s = {}, ε = {:.4}, {} facets",
        r.alpha, r.s, r.epsilon, r.terminal_facets
    );
    println!(
        "family: N = {} ({}) in {:.2} ms{}",
        r.n_sets,
        r.status,
        1e3 * r.family_seconds,
        seed("   (thesis: N = 219)")
    );
    if r.targets_reached == Some(false) {
        println!(
            "  family.contains_points NOT reached: Tᴺ misses {} of the required points",
            r.unreached_points.len()
        );
    }
    println!(
        "x₀ ∈ T^{}{}",
        r.x0_index
            .map_or("— (outside the DoA)".into(), |l| l.to_string()),
        seed("   (thesis: T⁹²)")
    );
    println!(
        "                                    ours ST-MPC   ours [34]{}",
        seed("  thesis ST-MPC thesis [34]")
    );
    println!(
        "time to transient stability from x₀ {:>11} {:>11}{}",
        f(r.t_s_stmpc),
        f(r.t_s_competitor),
        cols("6.3 s", "12.8 s")
    );
    if let Some(t) = &r.table {
        println!(
            "Table 3.3.1 ({} runs) worst t_s    {:>9.1} {unit} {:>9.1} {unit}{}{}",
            t.runs,
            t.stmpc.t_s,
            t.competitor.t_s,
            if t.competitor_never > 0 {
                format!(" ({} never)", t.competitor_never)
            } else {
                String::new()
            },
            cols("29.2 s", "51.5 s")
        );
        println!(
            "            worst e_s             {:>11.1} {:>11.1}{}",
            t.stmpc.e_s,
            t.competitor.e_s,
            cols("146.9", "338.8")
        );
        println!(
            "bound t_s ≤ N·T_s = {:.1} {unit} on every ST-MPC run: {}{}; constraint violations: state {}, input {}; largest index increase {}",
            r.t_s_bound,
            t.bound_holds,
            seed("   (thesis: 43.8 s)"),
            t.violations.state,
            t.violations.input,
            t.max_index_increase
        );
    }
    if !r.border.is_empty() {
        println!("DoA border runs (x₀ → t_s ST-MPC / [34]):");
        for b in &r.border {
            println!(
                "  [{:>8.2}, {:>7.3}] → {:>8} / {:>8}",
                b.x0[0],
                b.x0[1],
                f(b.t_s.stmpc),
                f(b.t_s.competitor)
            );
        }
    }
    println!("{COMPETITOR_NOTE}; it acts on the same linear model and disturbances as ST-MPC");
    if r.thesis_scenario {
        println!("the thesis's [34] numbers come from its nonlinear machine");
    }
    println!(
        "wrote {}/grid_timeseries.csv, grid_summary.json, grid_*.svg",
        out.display()
    );
}

/// The 10-generator study's tables.
pub fn print_ieee39(r: &crate::studies::ieee39::Ieee39Summary, out: &std::path::Path) {
    println!("scenario {}", r.scenario);
    println!(
        "classical model: max |P_m − P_g| = {:.1e} p.u. (Kron-reduced network vs power flow); max |ω̇| at the equilibrium after 1 s = {:.1e}",
        r.power_flow_mismatch, r.equilibrium_residual
    );
    println!(
        "10 families in parallel: {:.1} ms wall",
        1e3 * r.families_seconds
    );
    println!("bus      H [s]   M       D       e^(−D/M·T_s)   N    family");
    for g in &r.generators {
        println!(
            "{:<6} {:>7.1} {:>7.4} {:>7.4}   {:>7.4}     {:>4}  {:>6.1} ms",
            g.bus, g.h, g.m, g.d, g.omega_decay, g.n_sets, g.family_ms
        );
    }
    let f = |t: Option<f64>| t.map_or("never".to_string(), |v| format!("{v:.1}"));
    for c in &r.cases {
        println!(
            "case {}: per generator t_s [s] / max|ω| / energy / max|u| ≤ P̄_s / max|ε|",
            c.name
        );
        for ctrl in &c.controllers {
            let (name, gens) = (&ctrl.controller, &ctrl.generators);
            let row: Vec<String> = gens
                .iter()
                .map(|g| {
                    format!(
                        "{}:{}/{:.2}/{:.1}/{}/{:.2}",
                        g.bus,
                        f(g.t_s),
                        g.max_omega,
                        g.energy,
                        if g.within_ps { "y" } else { "n" },
                        g.max_comp_error
                    )
                })
                .collect();
            let outside: usize = gens.iter().map(|g| g.outside_doa).sum();
            println!(
                "  {name:<7} {}{}",
                row.join("  "),
                if outside > 0 {
                    format!("  (steps outside the DoA: {outside})")
                } else {
                    String::new()
                }
            );
        }
    }
    println!("[34]: the competitor, the saturated PD law u = sat(−α(δ − δ*) − βω) of the thesis's reference [34] on each compensated unit, [α, β] = network.competitor; none: no control");
    println!(
        "wrote {}/ieee39_summary.json, ieee39_<case>_timeseries.csv, ieee39_<case>_omega.svg",
        out.display()
    );
}

/// A certificate's verdict, its scales, margins and failures.
///
/// Every margin is `maxᵢ (h_inner(aᵢ) − bᵢ)`, a signed distance: `≤ 0` holds with that
/// much room, `> 0` is the violation. State-space margins are compared with
/// `ε_X = 10·eps·σ_X` and shown also relative to `σ_X` (X's extent, from the system
/// only); the input margins with `ε_U = 10·eps·σ_U` (U's extent).
pub fn print_certificate(c: &stmpc_engine::certify::Certificate) {
    println!(
        "certified: {} ({} vertices; margins are h_inner(a) − b: ≤ 0 holds, > 0 is the violation)",
        c.certified, c.vertices_checked
    );
    println!(
        "  checks by the {} path in {:.3} s",
        c.method.name(),
        c.seconds
    );
    if c.method == stmpc_engine::certify::Method::Exact {
        println!("  exact: every safety check below in rational arithmetic on the stored numbers, zero tolerance (a margin ≤ 0 holds; nesting, which only orders the on-line index, within ε_X); proved: Tˡ ⊆ X, every vertex v of Tˡ has u ∈ U with A·v + B·u ⊕ D ⊆ Tˡ⁻¹, T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹, T⁰ invariant under K with its inputs in U");
        for m in &c.exact_margins {
            let value = if m.zero {
                "0 exactly".to_string()
            } else if m.lower == m.upper {
                format!("{:e} exactly", m.upper)
            } else {
                format!("in [{:e}, {:e}]", m.lower, m.upper)
            };
            println!("    {:<44} {value}", m.check.to_string());
        }
    }
    println!(
        "  scales from the system only: σ_X = {} (X's extent), σ_U = {} (U's extent); tolerances ε_X = 10·eps·σ_X = {:.1e}, ε_U = {:.1e}",
        c.scale, c.input_scale, c.tolerance, c.input_tolerance
    );
    print!(
        "  verifier's eps = {:.1e}; the family records eps = {:.1e}",
        c.eps, c.family_eps
    );
    if c.eps == c.family_eps {
        println!();
    } else {
        println!(" (differs: the verifier's own policy decides, the file's is not used)");
    }
    println!("  covers {}", c.coverage);
    let x = |name: &str, m: f64| {
        println!(
            "  {name:<34} {m:>11.3e}  ({:>10.2e} σ_X)",
            c.relative(m, false)
        )
    };
    x("equilibrium residual", c.equilibrium_residual);
    x("x_eq ∈ T⁰", c.equilibrium_margin);
    if c.nesting_required {
        x("nesting Tˡ⁻¹ ⊆ Tˡ", c.nesting_margin);
    } else {
        x("nesting (not required: not nested)", c.nesting_margin);
    }
    x("Pre (every vertex reaches T̃ˡ⁻¹)", c.pre_margin);
    x("  checked vertices outside Tˡ by", c.vertex_residual);
    x("robust T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹", c.robust_margin);
    x("state Tˡ ⊆ X", c.state_margin);
    x("invariance A_K T⁰ ⊕ D ⊆ T⁰", c.invariance_margin);
    if let Some(m) = c.fixed_point_margin {
        x("fixed point Tᴺ ⊆ Tᴺ⁻¹ (converged)", m);
    }
    for (name, m) in [
        ("u_eq ∈ U", c.equilibrium_input_margin),
        ("terminal input K T⁰ + u_eq ⊆ U", c.input_margin),
    ] {
        println!(
            "  {name:<34} {m:>11.3e}  ({:>10.2e} σ_U)",
            c.relative(m, true)
        );
    }
    println!("  on-line inputs are projected onto U after the QP (each decision reports the distance moved, at most the QP's feasibility tolerance)");
    for f in &c.failures {
        println!("FAILED: {}", sanitize(&f.message));
    }
}

/// `s` with control characters replaced by `\u{…}` escapes (names in files are printed
/// to a terminal).
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|ch| {
            if ch.is_control() {
                format!("\\u{{{:x}}}", ch as u32)
            } else {
                ch.to_string()
            }
        })
        .collect()
}
