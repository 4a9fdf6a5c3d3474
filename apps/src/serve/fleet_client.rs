//! `stmpc fleet --server URL`: the fleet's classes designed by a `stmpc serve` server
//! instead of here, and the same fleet study run locally with the families it returns.
//!
//! Each class is sent as the canonical design the local run builds ([`fleet_spec`]: the
//! system, the design settings, and the target `B_δ ⊕ T⁰` of eq. (60) as a
//! [`BallTarget`]), so the server computes the very family `stmpc fleet` would compute,
//! and its cache answers a class it has seen before, from any fleet. The output (files,
//! report, JSON) is that of the local run but for the timings (`family_ms` is then the
//! server's time for the family, `step_us` the local simulation's).
//!
//! Entry points: [`fleet_spec`], [`design_classes_remote`]; the same body is what a
//! curl user sends to `POST /v1/fleets` (docs/service.md), which also takes the
//! fleet scenario file itself ([`crate::serve::ScenarioTranslator`]).

use crate::scenario::vehicles::FleetScenario;
use crate::studies::traffic::{class_design, class_from, ClassSummary};
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Duration;
use stmpc_graph::fleet::VehicleClass;
use stmpc_service::client::{check_family, Client};
use stmpc_service::spec::{content_hash, BallTarget, BodyFormat, DesignSpec, FleetSpec};

/// Where and how to ask: the server, its token, and how long to wait for the fleet.
#[derive(Debug, Clone)]
pub struct Remote {
    /// The server's URL (`http://127.0.0.1:7878`).
    pub url: String,
    /// The bearer token, if the server wants one.
    pub token: Option<String>,
    /// The longest wait for all the classes' families (submission, queue, computation,
    /// fetching), and for each request (a connect, a read).
    pub timeout: Duration,
}

/// The canonical design of class `c`: what [`crate::studies::traffic`] builds for it,
/// prepared (LQR, `T⁰`, the design's checks) to read its settings.
///
/// # Errors
/// As the local design: the class's model, an initial state with no equilibrium, a
/// check of the design that fails (naming the class and the stage).
fn class_spec(s: &FleetScenario, c: usize) -> Result<DesignSpec> {
    let cd = class_design(s, c)?;
    let p = cd
        .design
        .prepare()
        .map_err(|e| crate::studies::traffic::class_design_error(&cd.path, e))?;
    Ok(DesignSpec {
        system: p.sys.to_json(),
        settings: p.settings,
        contains_plus_terminal: vec![BallTarget {
            coordinates: cd.pos.to_vec(),
            radius: cd.delta,
        }],
        time_budget_s: None,
    })
}

/// The fleet as the service takes it: every class's canonical design by class name, and
/// every vehicle's class by its id (prepared in parallel, rayon).
///
/// # Errors
/// The scenario's validation, or the first class whose design fails its checks.
pub fn fleet_spec(s: &FleetScenario) -> Result<FleetSpec> {
    s.validate()?;
    let specs: Vec<DesignSpec> = (0..s.fleet.classes.len())
        .into_par_iter()
        .map(|c| class_spec(s, c))
        .collect::<Result<_>>()?;
    let classes = s
        .fleet
        .classes
        .iter()
        .map(|cl| cl.name.clone())
        .zip(specs)
        .collect();
    let vehicles = s
        .fleet
        .vehicles
        .iter()
        .map(|v| (v.id.to_string(), v.class.clone()))
        .collect();
    Ok(FleetSpec { classes, vehicles })
}

/// What a fleet submission answered for one class: its hash, and the job computing it
/// unless the family was cached.
fn submitted(answer: &serde_json::Value, class: &str) -> Result<(String, Option<String>)> {
    let a = &answer["classes"][class];
    let hash = a["hash"]
        .as_str()
        .with_context(|| format!("the server's answer has no classes.{class}.hash: {answer}"))?;
    Ok((hash.to_string(), a["job"].as_str().map(str::to_string)))
}

/// Every class of `s` designed by the server: the fleet submitted once (its classes
/// deduplicated and computed in parallel there), each job followed until it is done,
/// each family fetched as `.npz` (the stored controller bit for bit, faster to read than
/// its JSON), checked to be the class's design ([`check_family`]: the hash the server
/// answered with is the class's content hash, the system with its `U`, the settings,
/// `x_eq`, `u_eq`, the design hash, the controller) and checked as the local run checks
/// it ([`class_from`]). Every request and the whole wait end within `remote.timeout`.
/// `progress(done, total)` after each class's job.
///
/// # Errors
/// The server refusing the fleet (with its field), a failed or cancelled job, the
/// timeout, an answer that is not the class's design (naming the class and what
/// differs), a family that does not load or does not meet eq. (60).
pub fn design_classes_remote(
    s: &FleetScenario,
    remote: &Remote,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<(VehicleClass, ClassSummary)>> {
    let spec = fleet_spec(s)?;
    let client = Client::with_timeout(
        &remote.url,
        remote.token.clone(),
        remote.timeout.as_secs_f64(),
    )?;
    let body = serde_json::to_vec(&spec)?;
    let answer = client.submit("/v1/fleets", &body, BodyFormat::Json, remote.timeout)?;
    let total = s.fleet.classes.len();
    let mut hashes = BTreeMap::new();
    for cl in &s.fleet.classes {
        let name = &cl.name;
        let (hash, job) = submitted(&answer, name)?;
        let want = spec
            .classes
            .get(name)
            .map(content_hash)
            .with_context(|| format!("class {name:?}: not in the fleet's spec"))?;
        if hash != want {
            anyhow::bail!(
                "class {name:?}: the server answered with the hash {hash:?}, but the class's design has the content hash {want} (not using another design's family)"
            );
        }
        if let Some(job) = job {
            client
                .wait_job(&job, remote.timeout, &mut |_| {})
                .with_context(|| format!("class {name:?} (job {job})"))?;
        }
        progress(hashes.len() + 1, total);
        hashes.insert(name.clone(), hash);
    }
    // fetched and loaded in parallel (the client is shared: one agent, a connection per
    // thread); `.npz` is the stored controller bit for bit and reads faster than JSON
    (0..total)
        .into_par_iter()
        .map(|c| {
            let name = &s.fleet.classes[c].name;
            let context = || format!("class {name:?}: the server's family");
            let hash = &hashes[name];
            let bytes = client.family(hash, true).with_context(context)?;
            let (_, ctrl) =
                check_family(&spec.classes[name], hash, &bytes, true).with_context(context)?;
            let family_ms = 1e3 * ctrl.family().seconds.iter().sum::<f64>();
            class_from(s, c, ctrl, family_ms)
        })
        .collect()
}
