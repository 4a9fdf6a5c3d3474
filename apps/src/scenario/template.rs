//! Annotated scenario templates, printed by `stmpc scenario template [grid|fleet|ieee39]`:
//! every key of the schema with its default (or "required") and its meaning, as a file
//! that loads and runs as it is. The reference with the reasons is `docs/scenarios.md`;
//! a test walks each schema ([`crate::scenario::schema_keys::keys`]) and checks that
//! every key appears in its template and in the reference.
//!
//! Entry points: [`Template`], [`Template::text`].

/// Which kind of scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Template {
    /// One system: `stmpc grid`, `stmpc family`
    /// ([`Scenario`](crate::scenario::single::Scenario)).
    Grid,
    /// A fleet: `stmpc fleet`
    /// ([`FleetScenario`](crate::scenario::vehicles::FleetScenario)).
    Fleet,
    /// The 10-generator network: `stmpc grid --network ieee39`
    /// ([`Ieee39Scenario`](crate::scenario::network::Ieee39Scenario)).
    Ieee39,
}

impl Template {
    /// Every kind.
    pub const ALL: [Template; 3] = [Template::Grid, Template::Fleet, Template::Ieee39];

    /// The annotated template.
    pub fn text(self) -> &'static str {
        match self {
            Template::Grid => include_str!("templates/grid.toml"),
            Template::Fleet => include_str!("templates/fleet.toml"),
            Template::Ieee39 => include_str!("templates/ieee39.toml"),
        }
    }

    /// The name on the command line (`grid`, `fleet`, `ieee39`).
    pub fn name(self) -> &'static str {
        match self {
            Template::Grid => "grid",
            Template::Fleet => "fleet",
            Template::Ieee39 => "ieee39",
        }
    }
}
