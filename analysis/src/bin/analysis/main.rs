//! `analysis`: heritability, diversity and evolutionary dynamics of heredity run databases. This file is
//! the command line; each command lives in the module of its kind and runs through the library.

mod estimate;
mod individuals;
mod report;
mod robot;

use analysis::Trait;
use analysis::db::{self};
use clap::{Parser, Subcommand};

/// Reads heredity run databases (never writes them) and reports how heritable every robot trait is.
///
/// Databases are opened read-only and each is read from one snapshot, so a run that the master is still
/// writing can be analysed: its incomplete last generation is left out.
#[derive(Parser, Debug)]
#[command(name = "analysis", version, after_help = traits_help())]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The trait names `--trait`, `--by` and `--space-trait` accept, from the trait schema.
fn traits_help() -> String {
    format!("Traits: {}.", Trait::known_names())
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Writes every table (Markdown + CSV) and figure (PNG + SVG) with index.html and report.md.
    ///
    /// Example: analysis report --db runs/quick-tree.sqlite --db runs/quick-lsystem.sqlite --out report/
    Report(report::ReportArgs),
    /// Prints the ancestry of an individual as an indented tree with each ancestor's generation and fitness.
    ///
    /// Example: analysis lineage --db runs/quick-tree.sqlite --id 240 --depth 3
    Lineage(individuals::LineageArgs),
    /// Draws the ancestry of an individual as a family tree: one row per generation, the oldest at the top,
    /// each ancestor once (however many paths lead to it) as its robot's picture with its id, generation and
    /// speed, and an edge from each parent to its child. SVG (self-contained) or PNG, by the extension of
    /// --out.
    ///
    /// Example: analysis ancestry --db runs/quick-tree.sqlite --id 240 --depth 3 --out tree.svg
    Ancestry(individuals::AncestryArgs),
    /// Lists the best individuals of every generation of every run (a Markdown table).
    ///
    /// Example: analysis best --db runs/quick-tree.sqlite --top 3 --trait speed
    Best(individuals::BestArgs),
    /// Writes every individual with its traits and parents as CSV, for pandas or R.
    ///
    /// Several databases make one table whose first column, `database`, is each file's stem. A name ending
    /// in .gz is gzip-compressed (pandas.read_csv and R's read.csv read it as it is). An individual
    /// evaluated in a list of environments has the mean of its traits there; --environments writes what
    /// it measured in each.
    ///
    /// Example: analysis export --db runs/quick-tree.sqlite --out individuals.csv
    /// Example: analysis export --db study/tree.sqlite --db study/lsystem.sqlite --out study.csv.gz
    /// Example: analysis export --db gxe/tree.sqlite --out gxe.csv.gz --environments gxe-by-ground.csv.gz
    Export(individuals::ExportArgs),
    /// Writes a robot as models other simulators load: MJCF (MuJoCo) and URDF, with its gait.
    ///
    /// Writes NAME.xml (MJCF: every module's box with its mass, the hinges with their limits and rotor
    /// inertia, a position actuator per servo, friction, the ground and the start pose), NAME.urdf (links
    /// with their inertia, revolute joints) and NAME.gait.csv (every joint's target at each control tick:
    /// the brain is open-loop, so this is the whole controller), with the settings the robot is simulated
    /// with. Each file names the commit and the robot it came from. All three are written or none.
    ///
    /// Example: analysis export-model --db runs/quick-tree.sqlite --id 240 --out models/
    ExportModel(robot::ExportModelArgs),
    /// Draws a robot's body in its start pose as a PNG or SVG picture (by the extension of --out).
    ///
    /// Every module is drawn as its boxes, coloured by kind (core yellow, brick blue, joint red, with its
    /// hinge axis in black), on the ground of its experiment's (or --config's) environment: a grid one cell
    /// wide on flat ground, turned with the robot on a slope, terraces for steps, a shaded relief for rough
    /// ground.
    ///
    /// Example: analysis render --db runs/quick-tree.sqlite --id 240 --out robot.png
    Render(robot::RenderArgs),
    /// Simulates a robot's evaluation again and writes its gait as an animated GIF or one self-contained
    /// HTML page (by the extension of --out), saying whether speed and balance equal the stored ones.
    ///
    /// The frames follow the core over the ground it was evaluated on, with its path so far on the ground
    /// and the time and average speed in a corner; the HTML page can play, pause, scrub and turn the camera
    /// (drag). A stored individual is simulated with its experiment's settings (with a list of
    /// environments, in its first or the one --environment names, and checked against the result stored
    /// there); a body file gets the reference gait. An individual whose evaluation failed is drawn as far
    /// as its simulation goes (its start pose at least) with the failure stated; one not evaluated yet is
    /// refused.
    ///
    /// Example: analysis replay --db runs/quick-tree.sqlite --id 240 --out robot.gif
    Replay(robot::ReplayArgs),
    /// Heritability of every trait and encoding by one estimator: a table, or JSON with --json.
    ///
    /// midparent: the paper's slope of offspring on midparent, generation 1 on generation 0, pooled over the
    /// runs of an encoding, with a 1000-resample bootstrap interval (the report's first-generation table).
    ///
    /// animal: the animal model fitted by REML over each run's whole pedigree (generation a fixed effect) and
    /// over the runs of an encoding pooled (run and generation fixed): h² with its standard error and 95 %
    /// profile-likelihood interval, σ²_A, σ²_E, the log-likelihood, and the animals, base animals and records
    /// used, or why h² is not estimable. Robots whose evaluation failed stay in the pedigree without a record.
    /// A full study's pooled fit takes seconds per trait; --trait narrows it.
    ///
    /// realised: of fitness (the selected trait) only, per run and over the runs of an encoding pooled: the
    /// slope through the origin of the cumulative response on the cumulative selection differential over the
    /// generations, with its standard error and 95 % interval under drift and the sampling error of the
    /// generation means (both estimated from the runs), the per-generation slope of R on S, and beside them the
    /// paper's estimator and the animal model's h² of fitness over the same runs.
    ///
    /// --inheritance mosaic builds A from the shares crossover gave each parent (stored with every child
    /// since schema 4; for older runs recovered by breeding each child again, which this command does and
    /// reports) instead of half each.
    ///
    /// Example: analysis heritability --method animal --db study/tree.sqlite --trait speed --json
    ///
    /// Example: analysis heritability --method realised --db study/tree.sqlite --db study/lsystem.sqlite
    Heritability(estimate::HeritabilityArgs),
    /// Genetic correlations between traits per encoding, as a matrix (r_A with its 95 % interval, h² on the
    /// diagonal), or JSON with --json.
    ///
    /// Falconer's estimator from midparent-offspring cross-covariances, symmetrised:
    /// r_A = ½ [cov(X_mp, Y_o) + cov(Y_mp, X_o)] / √(cov(X_mp, X_o) cov(Y_mp, Y_o)), each run's offspring
    /// generation centred on its own means, pooled over the runs of an encoding; the interval is a percentile
    /// bootstrap over families (the offspring of one pair of parents). A pair whose trait has a
    /// midparent-offspring covariance ≤ 0 is "not estimable", with the covariance. Offspring lacking a trait,
    /// or with a failed parent, are left out and counted.
    ///
    /// Example: analysis genetic-correlations --db study/tree.sqlite --db study/lsystem.sqlite
    /// Example: analysis genetic-correlations --db study/tree.sqlite --generations all --trait speed --trait size
    GeneticCorrelations(estimate::GeneticCorrelationsArgs),
    /// Lists the trait names with their units.
    Traits,
}

/// Prints the error with its causes on one line (no backtrace: these are input errors, not bugs).
fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match runtime.block_on(run(cli)) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

async fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Report(args) => args.run().await,
        Command::Lineage(args) => args.run().await,
        Command::Ancestry(args) => args.run().await,
        Command::Best(args) => args.run().await,
        Command::Export(args) => args.run().await,
        Command::ExportModel(args) => args.run().await,
        Command::Render(args) => args.run().await,
        Command::Replay(args) => args.run().await,
        Command::Heritability(args) => args.run().await,
        Command::GeneticCorrelations(args) => args.run().await,
        Command::Traits => {
            for t in Trait::ALL {
                match t.unit() {
                    Some(u) => println!("{:<11} {u}", t.name()),
                    None => println!("{}", t.name()),
                }
            }
            Ok(())
        }
    }
}

fn parse_traits(names: &[String]) -> anyhow::Result<Vec<Trait>> {
    let mut out = Vec::new();
    for n in names {
        let t: Trait = n.parse()?;
        if !out.contains(&t) {
            out.push(t);
        }
    }
    Ok(out)
}

/// Says on stderr how the parents' shares of each run without stored ones were recovered.
fn report_recoveries(recoveries: &[db::Recovery]) {
    for r in recoveries {
        let problem = match (&r.problem, r.differed) {
            (Some(p), _) => format!(" ({p})"),
            (None, 0) => String::new(),
            (None, n) => format!("; {n} came out differently (bred by other operators)"),
        };
        eprintln!(
            "{}: parent shares of {} children recovered by breeding them again{problem}",
            r.run, r.recovered
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed_and_the_help_lists_the_traits() {
        Cli::command().debug_assert();
        let help = Cli::command().render_long_help().to_string();
        for t in Trait::ALL {
            assert!(help.contains(t.name()), "the help does not list {t}");
        }
    }
}
