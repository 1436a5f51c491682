//! Where a generated report came from: the date, the crate's revision, and a bench run's
//! [`Provenance`] (adapter, date, revision, command).

/// The current date and time in UTC, as `date -u` prints it ("unknown" without `date`).
pub fn today() -> String {
    std::process::Command::new("date")
        .arg("-u")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// `git describe --always --dirty` of the crate the example was built from, or why there is
/// none.
pub fn crate_revision() -> String {
    std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "describe",
            "--always",
            "--dirty",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown (not built from a git checkout)".into())
}

/// Where a bench's measurements came from: the adapter, when, from which revision, by which
/// command. Both benches write it into their run tables and print it in their reports.
#[derive(Clone, Debug, PartialEq)]
pub struct Provenance {
    /// The adapter, as `GpuContext::describe` says it.
    pub adapter: String,
    /// Whether the adapter is a CPU rasteriser (lavapipe), whose timestamps miss work.
    pub cpu_adapter: bool,
    /// When the run was made ([`today`]).
    pub date: String,
    /// The crate's revision ([`crate_revision`]).
    pub revision: String,
    /// The command line.
    pub command: String,
}

impl Provenance {
    /// This run on `ctx`, started by `command`.
    pub fn of_run(ctx: &crepuscular::gpu::GpuContext, command: &str) -> Provenance {
        Provenance {
            adapter: ctx.describe(),
            cpu_adapter: ctx.info.device_type == wgpu::DeviceType::Cpu,
            date: today(),
            revision: crate_revision(),
            command: command.to_string(),
        }
    }

    /// Its `key,value` pairs for a run table.
    pub fn pairs(&self) -> Vec<(&'static str, String)> {
        vec![
            ("adapter", self.adapter.clone()),
            ("cpu_adapter", self.cpu_adapter.to_string()),
            ("date", self.date.clone()),
            ("revision", self.revision.clone()),
            ("command", self.command.clone()),
        ]
    }

    /// Reads [`Provenance::pairs`] back from a run table.
    pub fn read(table: &crate::csv::Table) -> Result<Provenance, String> {
        let text = |key: &str| table.value(key).map(str::to_string);
        Ok(Provenance {
            adapter: text("adapter")?,
            cpu_adapter: table.parse_value("cpu_adapter")?,
            date: text("date")?,
            revision: text("revision")?,
            command: text("command")?,
        })
    }
}
