//! Commands that list or draw stored individuals: `lineage`, `ancestry`, `best`, `export`.

use analysis::db::{self, Database};
use analysis::render;
use analysis::{Trait, table::Table};
use anyhow::bail;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub(crate) struct LineageArgs {
    /// The run database.
    #[arg(long, value_name = "FILE")]
    db: PathBuf,
    /// Row id of the individual (the `id` column of `individuals`).
    #[arg(long, value_name = "N")]
    id: i64,
    /// Generations to go back.
    #[arg(long, default_value_t = 3, value_name = "D")]
    depth: u32,
    /// A trait to show beside fitness.
    #[arg(long = "trait", value_name = "NAME", default_value = "fitness")]
    trait_: String,
}

impl LineageArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            db,
            id,
            depth,
            trait_,
        } = self;
        let shown: Trait = trait_.parse()?;
        let database = Database::open(&db).await?;
        let l = db::lineage(&database, id, depth, shown).await?;
        print!("{}", l.render());
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub(crate) struct AncestryArgs {
    /// The run database.
    #[arg(long, value_name = "FILE")]
    db: PathBuf,
    /// Row id of the individual (the `id` column of `individuals`).
    #[arg(long, value_name = "N")]
    id: i64,
    /// Generations to go back (1 to 8).
    #[arg(long, default_value_t = 3, value_name = "D")]
    depth: u32,
    /// The picture to write: .svg or .png.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Side of each robot's picture in pixels (default: by the number of ancestors in the widest row).
    #[arg(long, value_name = "PX", value_parser = clap::value_parser!(u32).range(48..=1024))]
    size: Option<u32>,
}

impl AncestryArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            db,
            id,
            depth,
            out,
            size,
        } = self;
        let started = Instant::now();
        analysis::ancestry::check_depth(depth)?;
        if render::Image::of_path(&out).is_none() {
            bail!(
                "cannot tell the picture format of {}: the name must end in .svg or .png",
                out.display()
            );
        }
        let database = Database::open(&db).await?;
        let tree = analysis::ancestry::load(&database, id, depth).await;
        database.close().await;
        let tree = tree?;
        let layout = analysis::ancestry::write(&tree, &out, size)?;
        let undrawn = tree.nodes.values().filter(|n| n.body.is_err()).count();
        eprintln!(
            "wrote {} ({} individuals in {} generations, pictures {} px{}) in {:.2} s",
            out.display(),
            tree.nodes.len(),
            layout.rows.len(),
            layout.cell,
            if undrawn > 0 {
                format!(", {undrawn} that cannot be drawn shown as boxes saying why")
            } else {
                String::new()
            },
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub(crate) struct BestArgs {
    /// The run database.
    #[arg(long, value_name = "FILE")]
    db: PathBuf,
    /// Individuals per generation.
    #[arg(long, default_value_t = 1, value_name = "K")]
    top: u32,
    /// The trait to rank by (highest first).
    #[arg(long = "trait", value_name = "NAME", default_value = "fitness")]
    trait_: String,
}

impl BestArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self { db, top, trait_ } = self;
        let by: Trait = trait_.parse()?;
        if top == 0 {
            bail!("--top must be at least 1");
        }
        let database = Database::open(&db).await?;
        let rows = db::best(&database, top, by).await?;
        if rows.is_empty() {
            eprintln!("no evaluated individual has a value of {by} yet");
        }
        let table: Table = db::best_table(&rows, by);
        print!("{}", table.to_markdown());
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub(crate) struct ExportArgs {
    /// A run database (repeat for several).
    #[arg(long = "db", value_name = "FILE", required = true)]
    dbs: Vec<PathBuf>,
    /// The CSV file to write (.csv, or .csv.gz compressed).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Also write each individual's result in each environment of a list (the config's `environments`):
    /// one row per individual and environment, with the environment's index and name (.csv or .csv.gz).
    #[arg(long, value_name = "FILE")]
    environments: Option<PathBuf>,
}

impl ExportArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            dbs,
            out,
            environments,
        } = self;
        let mut databases = Vec::with_capacity(dbs.len());
        for d in &dbs {
            databases.push(Database::open(d).await?);
        }
        let written = export(&databases, &out, environments.as_deref()).await;
        for d in databases {
            d.close().await;
        }
        let (individuals, per_environment) = written?;
        println!("wrote {individuals} individuals to {}", out.display());
        match (environments, per_environment) {
            (Some(path), n) => println!("wrote {n} results in environments to {}", path.display()),
            (None, n) if n > 0 => eprintln!(
                "note: these databases hold {n} results in environments; --environments FILE writes them"
            ),
            (None, _) => {}
        }
        Ok(())
    }
}

/// Writes the individuals to `out` and, when `environments` names a file, the results in environments to
/// it; returns how many individuals were written and how many results in environments the databases hold.
async fn export(
    databases: &[Database],
    out: &Path,
    environments: Option<&Path>,
) -> anyhow::Result<(usize, usize)> {
    let individuals = db::export_all(databases, out, db::Export::Individuals).await?;
    let per_environment = match environments {
        Some(path) => db::export_all(databases, path, db::Export::Environments).await?,
        None => {
            let mut n = 0;
            for d in databases {
                n += d.snapshot().await?.environment_results().await?.len();
            }
            n
        }
    };
    Ok((individuals, per_environment))
}
