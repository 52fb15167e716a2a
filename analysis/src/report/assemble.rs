//! Computes every analysis over a data set and writes the report directory.

use super::{Item, Section, Thumbnail, html, markdown, relative};
use crate::dataset::Dataset;
use crate::error::{AnalysisError, Result};
use crate::format::number;
use crate::gallery::{Gallery, Place};
use crate::plots::{
    self, AnyFigure, BandFigure, FigureFiles, Histogram, HistogramPanel, Line, Panel, Scatter,
};
use crate::render::{self, Render, Scene};
use crate::robots::Bodies;
use crate::stats::animal::Inheritance;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::heritability::Heritability;
use crate::study::animal::{self, AnimalRow};
use crate::study::extremes::{Extreme, extremes};
use crate::study::first_generation::{
    HeritabilityRow, heritability_rows, heritability_table, influence_table,
};
use crate::study::genetic_correlations::{
    Generations, correlation_matrices, pairs_table as correlation_pairs_table,
};
use crate::study::overall::{Space, overall_diversity, overall_table};
use crate::study::series::{Metric, series_tables, trait_series};
use crate::study::{breeder, realised, series::EncodingSeries};
use crate::table::{Cell, Table, write_file};
use crate::traits::Trait;
use crate::trajectory::Trajectories;
use std::path::{Path, PathBuf};

/// What the report covers and how.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// Traits to analyse; `None` for every trait with values (fitness left out when it equals speed).
    pub traits: Option<Vec<Trait>>,
    /// Axes of the overall trait space.
    pub space: Vec<Trait>,
    /// Bootstrap of the heritability intervals.
    pub bootstrap: BootstrapConfig,
    /// Threads that draw figures.
    pub threads: usize,
    /// Robots to draw in the gallery section (none: no gallery).
    pub gallery: Option<Gallery>,
    /// Bodies of the labelled points of the first-generation scatter plots, drawn beside them (none: the
    /// points are labelled without pictures); see [`crate::study::extremes::first_generation_ids`].
    pub bodies: Option<Bodies>,
    /// The best robots' paths, simulated again (none: no trajectory section).
    pub trajectories: Option<Trajectories>,
    /// Whether every gallery robot gets a replay page (`replays/`), simulated on `threads` threads.
    pub replays: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            traits: None,
            space: Trait::PAPER.to_vec(),
            bootstrap: BootstrapConfig::default(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            gallery: None,
            bodies: None,
            trajectories: None,
            replays: true,
        }
    }
}

/// What a report wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// `index.html`.
    pub index: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// Every table file (Markdown and CSV) and every config file.
    pub tables: Vec<PathBuf>,
    /// Every figure.
    pub figures: Vec<FigureFiles>,
    /// Every gallery picture (PNG and SVG).
    pub pictures: Vec<PathBuf>,
    /// Every replay page of the gallery.
    pub replays: Vec<PathBuf>,
    /// Notes about the data (runs still being written, traits left out).
    pub notes: Vec<String>,
}

/// Every trait with values, with fitness left out when it equals speed everywhere (and a note saying so).
pub fn default_traits(dataset: &Dataset) -> (Vec<Trait>, Option<String>) {
    let mut t = dataset.traits_present();
    if dataset.fitness_is_speed() && t.contains(&Trait::SPEED) && t.contains(&Trait::FITNESS) {
        t.retain(|&x| x != Trait::FITNESS);
        let note = "Every run selected on speed, so fitness is shown once, as speed.";
        return (t, Some(note.to_string()));
    }
    (t, None)
}

/// A file stem made of letters, digits, '-' and '_' only.
pub(crate) fn stem(parts: &[&str]) -> String {
    parts
        .iter()
        .map(|p| {
            p.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' {
                        c.to_ascii_lowercase()
                    } else {
                        '_'
                    }
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("_")
}

/// Computes every analysis of `dataset` and writes the report into `out`.
pub fn write_report(
    dataset: &Dataset,
    out: &Path,
    options: &ReportOptions,
) -> Result<ReportSummary> {
    if dataset.runs.is_empty() {
        return Err(AnalysisError::NoData(
            "the databases hold no experiment runs".into(),
        ));
    }
    if dataset.runs.iter().all(|r| r.complete_generations() == 0) {
        return Err(AnalysisError::NoData(
            "no run has a completely evaluated generation yet".into(),
        ));
    }
    let mut notes = data_notes(dataset);
    let traits = match &options.traits {
        Some(t) => t.clone(),
        None => {
            let (t, note) = default_traits(dataset);
            notes.extend(note);
            t
        }
    };
    let encodings = dataset.encodings();
    let colour_of = |e: &str| plots::encoding_colour(e, &encodings);
    let tables_dir = out.join("tables");
    let figures_dir = out.join("figures");
    let mut tables: Vec<(Table, Option<Table>)> = Vec::new();
    let mut figures: Vec<(AnyFigure, String)> = Vec::new();
    let mut sections = Vec::new();
    let mut pictures = Vec::new();

    // Runs.
    let runs = runs_table(dataset);
    sections.push(Section {
        title: "Runs".into(),
        intro: "Every run read. Only completely evaluated generations are analysed, so a run still being \
                written counts up to its last complete generation."
            .into(),
        grid: false,
        items: vec![table_item(&runs, "One row per run (experiment row) of each database; planned, written and complete count \
             generations, ok, failed and pending count individuals.", false)],
    });
    tables.push((runs, None));
    // Its own table, so that the runs table stays the one older builds wrote.
    let (engines, configs) = super::provenance::provenance(dataset);
    sections.push(Section {
        title: "Code, engines and configs".into(),
        intro: "The code that created each run (package version and git commit), the engine that evaluated it \
                (`sim::ENGINE`: a hash of the simulating code, the compiler and the target; runs of different \
                engines may not simulate alike) and the config it ran, as stored in the database and written \
                beside this report."
            .into(),
        grid: false,
        items: vec![table_item(
            &engines,
            "One row per run; unknown for databases written before the commit or the engine was recorded \
             (the code column then holds the package version alone).",
            false,
        )],
    });
    tables.push((engines, None));

    // First generation.
    let b = &options.bootstrap;
    let first = heritability_rows(dataset, &traits, 1, b);
    let first_table = heritability_table(
        "first_generation",
        "Heritability between generation 0 and 1, pooled over runs",
        &first,
    );
    let boot = format!("{} resamples of the pairs, seed {}", b.replicates, b.seed);
    let mut items = vec![table_item(
        &first_table,
        &format!(
            "h² is the least-squares slope of offspring (generation 1) on midparent (generation 0) values, \
             pooled over the runs of each encoding; se is its standard error, ci the {:.0} % percentile \
             bootstrap interval ({boot}); failed and missing count offspring left out because an evaluation \
             failed or a value is missing.",
            b.level * 100.0
        ),
        false,
    )];
    let mut drawn = std::collections::HashMap::new();
    for row in &first {
        let s = stem(&["scatter", &row.encoding, row.trait_.name()]);
        let ends = extremes(dataset, &row.encoding, row.trait_, 1);
        let mut figure = scatter(row, colour_of(&row.encoding));
        figure.labels = ends
            .iter()
            .map(|e| plots::Label {
                point: (e.midparent, e.offspring),
                text: format!("#{}", e.id),
            })
            .collect();
        figures.push((AnyFigure::Scatter(figure), s.clone()));
        let mut caption = scatter_caption(row);
        if !ends.is_empty() {
            caption.push_str(
                " Ringed and named by id: the offspring with the highest and lowest values and those with \
                 the highest and lowest midparent values.",
            );
        }
        let mut item = figure_item(
            &format!("{} — {}", row.trait_, row.encoding),
            &caption,
            &figures_dir,
            &s,
            out,
        );
        if let (
            Some(bodies),
            Item::Figure {
                pictures: shown, ..
            },
        ) = (&options.bodies, &mut item)
        {
            for e in &ends {
                shown.push(extreme_thumbnail(
                    dataset,
                    row.trait_,
                    e,
                    bodies,
                    out,
                    &mut drawn,
                    &mut pictures,
                )?);
            }
        }
        items.push(item);
    }
    sections.push(Section {
        title: "Heritability in the first generation".into(),
        intro: "The paper's main measurement: how much of the parents' trait values the first offspring \
                inherit. In each scatter plot the red line is the regression of offspring (generation 1) on \
                midparent values (generation 0), whose slope is h², and the dashed line is the 45° line, h² = 1."
            .into(),
        grid: true,
        items,
    });
    tables.push((first_table, None));

    // The same estimator on the log scale, and how far each estimate moves without its most influential pairs.
    let (logged, scales) = dataset.on_log_scale();
    let log_traits: Vec<Trait> = traits
        .iter()
        .copied()
        .filter(|t| scales[t.index()].offset.is_ok())
        .collect();
    let first_log = heritability_rows(&logged, &log_traits, 1, b);
    let first_log_table = heritability_table(
        "first_generation_log",
        "Heritability between generation 0 and 1 on the log scale, pooled over runs",
        &first_log,
    );
    let influence_raw = influence_table(
        "influence",
        "The first generation's h² without its 1 % most influential pairs",
        &first,
    );
    let influence_log = influence_table(
        "influence_log",
        "The first generation's h² on the log scale without its 1 % most influential pairs",
        &first_log,
    );
    let offsets: Vec<String> = log_traits
        .iter()
        .filter_map(|t| {
            let c = scales[t.index()].offset.ok()?;
            Some(format!("{} {}", t.name(), number(c)))
        })
        .collect();
    sections.push(Section {
        title: "Heritability on the log scale, and its most influential pairs".into(),
        intro: format!(
            "Speed is strongly right-skewed: most first-generation robots barely move and a few move fast, so \
             on the raw scale a handful of high-leverage pairs can set the slope. The first table is the \
             paper's estimator on log(x + c), c one hundredth of the trait's median over every robot \
             analysed ({}; analysis/README.md says why); the others give h² without the 1 % of pairs whose \
             removal alone moves the slope most (largest |DFBETA|), on each scale.",
            offsets.join(", ")
        ),
        grid: false,
        items: vec![
            table_item(
                &first_log_table,
                &format!("As the first-generation table, on the log scale ({boot})."),
                false,
            ),
            table_item(
                &influence_raw,
                "left_out pairs (1 %, rounded up) removed; shift = h2_without − h2.",
                false,
            ),
            table_item(
                &influence_log,
                "As above, on the log scale.",
                true,
            ),
        ],
    });
    tables.push((first_log_table, None));
    tables.push((influence_raw, None));
    tables.push((influence_log, None));

    // Generation 0 fitness.
    let hist = fitness_histogram(dataset, &encodings, &colour_of);
    figures.push((AnyFigure::Histogram(hist), "fitness_generation0".into()));
    sections.push(Section {
        title: "Fitness of the initial population".into(),
        intro: "What selection starts from.".into(),
        grid: false,
        items: vec![figure_item(
            "Fitness in generation 0",
            "Distribution of fitness in generation 0 (the random initial population), pooled over runs, one \
             panel per encoding on shared bins.",
            &figures_dir,
            "fitness_generation0",
            out,
        )],
    });

    // Per-generation series.
    let mut items = Vec::new();
    for &t in &traits {
        let series = trait_series(dataset, t);
        let s = stem(&["series", t.name()]);
        figures.push((
            AnyFigure::Bands(series_figure(t, &series, &colour_of)),
            s.clone(),
        ));
        items.push(figure_item(
            &format!("{t} over generations"),
            &format!(
                "Population median of {t}, its change from the previous generation, h² from each generation \
                 to the next, and diversity (per individual the mean absolute difference to the others, median \
                 over the population); lines: median over runs; bands: inter-quartile range over runs; gaps: \
                 undefined values."
            ),
            &figures_dir,
            &s,
            out,
        ));
        let (compact, full) = series_tables(t, &series);
        items.push(table_item(&compact, "The same series as numbers: median over runs with the inter-quartile range in brackets (the CSV \
             has the quartiles as columns).",
            true,
        ));
        tables.push((compact, Some(full)));
    }
    sections.push(Section {
        title: "Evolution of each trait".into(),
        intro: "Per-generation dynamics of every trait, encodings overlaid.".into(),
        grid: false,
        items,
    });

    // Overall diversity.
    let mut items = Vec::new();
    match Space::fit(dataset, &options.space) {
        Some(space) => {
            let series = overall_diversity(dataset, &space);
            let axes = options
                .space
                .iter()
                .map(|t| t.name())
                .collect::<Vec<_>>()
                .join(", ");
            let figure = BandFigure {
                title: None,
                panels: vec![Panel {
                    title: format!("overall diversity in the space of {axes}"),
                    x_label: "generation".into(),
                    y_label: "mean distance (normalised traits)".into(),
                    lines: series
                        .iter()
                        .map(|(e, bands)| Line {
                            label: {
                                let runs = dataset.runs_of(e).count();
                                format!("{e} ({runs} run{})", if runs == 1 { "" } else { "s" })
                            },
                            colour: colour_of(e),
                            bands: bands.clone(),
                        })
                        .collect(),
                    zero_line: false,
                }],
                columns: 1,
                panel_size: (900, 520),
            };
            figures.push((AnyFigure::Bands(figure), "overall_diversity".into()));
            let explanation = format!(
                "Traits ({axes}) min-max normalised over the whole data set; per individual the mean Euclidean \
                 distance to the others of its generation, median over the population; median and \
                 inter-quartile range over runs."
            );
            items.push(figure_item(
                "Overall diversity",
                &explanation,
                &figures_dir,
                "overall_diversity",
                out,
            ));
            let table = overall_table(&series, &space);
            items.push(table_item(&table, &explanation, true));
            tables.push((table, None));
        }
        None => notes.push(format!(
            "Overall diversity is left out: a trait of its space ({}) has no value.",
            options
                .space
                .iter()
                .map(|t| t.name())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
    sections.push(Section {
        title: "Diversity in the whole trait space".into(),
        intro: "Exploration of the population across all traits at once.".into(),
        grid: false,
        items,
    });

    // Breeder's equation.
    let rows = breeder::all_rows(dataset);
    let summary = breeder::summarise_rows(dataset, &rows);
    let summary_table = breeder::summary_table(&summary);
    let runs_table = breeder::runs_table(&rows);
    let explanation = "S: mean fitness of the selected parents (each counted once per child) minus the \
                       population mean; predicted R = h² S with h² of fitness from generation g to g+1; \
                       realised R: offspring mean minus parent-generation mean.";
    figures.push((
        AnyFigure::Bands(breeder_figure(&summary)),
        "breeders_equation".into(),
    ));
    sections.push(Section {
        title: "Breeder's equation".into(),
        intro:
            "A check the paper does not make: does h² predict the response to selection (R = h² S)?"
                .into(),
        grid: false,
        items: vec![
            figure_item(
                "Breeder's equation for fitness",
                &format!("{explanation} Medians over runs, bands: inter-quartile range over runs."),
                &figures_dir,
                "breeders_equation",
                out,
            ),
            table_item(
                &summary_table,
                &format!("{explanation} Medians over runs."),
                true,
            ),
            table_item(
                &runs_table,
                &format!("{explanation} One row per run and generation."),
                true,
            ),
        ],
    });
    tables.push((summary_table, None));
    tables.push((runs_table, None));

    // The animal model of fitness and the paper's traits, under both relationship matrices; the Mendelian fit
    // of fitness also stands beside the realised heritability.
    let mut animal_traits = vec![Trait::FITNESS];
    animal_traits.extend(
        options
            .space
            .iter()
            .copied()
            .filter(|t| *t != Trait::FITNESS && (traits.contains(t) || *t == Trait::SPEED)),
    );
    let mut fits: Vec<(Inheritance, Vec<AnimalRow>)> = Vec::new();
    for inheritance in [Inheritance::Mendelian, Inheritance::Mosaic] {
        match animal::animal_rows(dataset, &animal_traits, inheritance, |_| {}) {
            Ok(rows) => fits.push((inheritance, rows)),
            Err(e) => notes.push(format!("No {} animal model: {e}", inheritance.name())),
        }
    }
    let animal = fits
        .iter()
        .find(|(i, _)| *i == Inheritance::Mendelian)
        .map(|(_, rows)| rows.clone());
    if !fits.is_empty() {
        let all: Vec<AnimalRow> = fits.into_iter().flat_map(|(_, rows)| rows).collect();
        let animal_table = animal::animal_table(&all);
        sections.push(Section {
            title: "Animal model".into(),
            intro: "Heritability by REML over each run's whole pedigree (generation a fixed effect) and over \
                    the runs of an encoding pooled (run and generation fixed), with two relationship matrices: \
                    Mendelian, each parent giving half of the child, and mosaic, each parent giving the share \
                    of the child's genes crossover gave it (stored with each child, or recovered by breeding \
                    it again). Both fits have the same records and parameters, so the higher log-likelihood \
                    is the matrix the data support (analysis/README.md, \"The animal model\")."
                .into(),
            grid: false,
            items: vec![table_item(
                &animal_table,
                "One row per trait, relationship matrix and run or pool; h² with its SE and 95 % \
                 profile-likelihood interval, σ²_A, σ²_E and the log-likelihood, or why h² is not estimable.",
                false,
            )],
        });
        tables.push((animal_table, None));
    }
    let realised_rows = realised::realised_rows(dataset, &options.bootstrap, animal.as_deref());
    let realised_table = realised::realised_table(&realised_rows);
    sections.push(Section {
        title: "Realised heritability".into(),
        intro: "The heritability of fitness the runs realised: the slope through the origin of the cumulative \
                response on the cumulative selection differential over the generations (Falconer & Mackay, \
                ch. 11), with its 95 % interval under drift and the sampling error of generation means, beside \
                the paper's estimator (generation 1 on 0) and the animal model (REML, whole pedigree)."
            .into(),
        grid: false,
        items: vec![table_item(
            &realised_table,
            "One row per run and, with two runs or more, per encoding pooled; cumulative S and R are those at \
             the last generation (the mean over runs when pooled); the per-generation slope is Σ S R / Σ S².",
            false,
        )],
    });
    tables.push((realised_table, None));

    // Genetic correlations between the paper's traits (those analysed), per encoding.
    let shown: Vec<Trait> = options
        .space
        .iter()
        .copied()
        .filter(|t| traits.contains(t) || *t == Trait::SPEED)
        .collect();
    if shown.len() >= 2 {
        let mut items = Vec::new();
        let mut all = Vec::new();
        for generations in [Generations::First, Generations::All] {
            let matrices = correlation_matrices(dataset, &shown, generations, &options.bootstrap);
            for m in &matrices {
                let t = m.table();
                items.push(table_item(
                    &t,
                    &format!(
                        "r_A with its 95 % bootstrap interval over families, {}; \"not estimable\" where a \
                         trait's midparent-offspring covariance is ≤ 0 (the long table says which).",
                        generations.label()
                    ),
                    generations == Generations::All,
                ));
                tables.push((t, None));
            }
            all.extend(matrices);
        }
        let long = correlation_pairs_table(&all);
        items.push(table_item(
            &long,
            "Every pair with its covariances, interval and notes.",
            true,
        ));
        tables.push((long, None));
        sections.push(Section {
            title: "Genetic correlations".into(),
            intro: "Falconer's estimator from midparent-offspring cross-covariances, symmetrised: \
                    r_A = ½ [cov(X_mp, Y_o) + cov(Y_mp, X_o)] / √(cov(X_mp, X_o) cov(Y_mp, Y_o)), each run's \
                    offspring generation centred on its own means, runs of an encoding pooled. Selection on \
                    fitness changes the parents' covariances, so traits correlated with fitness are read with \
                    care (see the README)."
                .into(),
            grid: false,
            items,
        });
    }

    // Gallery.
    const BALANCE: Trait = Trait::PAPER[5];
    let mut replays = Vec::new();
    if let Some(gallery) = &options.gallery {
        notes.extend(gallery.notes.iter().cloned());
        let pages = if options.replays {
            let (pages, replay_notes) = write_replays(dataset, gallery, out, options.threads)?;
            notes.extend(replay_notes);
            pages
        } else {
            ReplayPages::new()
        };
        replays.extend(pages.values().map(|rel| out.join(rel)));
        let dir = out.join("gallery");
        std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
            path: dir.clone(),
            source,
        })?;
        let picture = Render {
            size: 240,
            ..Render::default()
        };
        let mut items = Vec::new();
        for e in &gallery.entries {
            let run = &dataset.runs[e.run];
            let stem = format!("run{}_g{}_id{}", e.run, e.generation, e.id);
            let scene = Scene::of_body(&e.body);
            for ext in ["png", "svg"] {
                let path = dir.join(format!("{stem}.{ext}"));
                render::write_picture(&scene, &picture, &path)?;
                pictures.push(path);
            }
            let which = match e.place {
                Place::BestOf => "best".to_string(),
                Place::TopOfLast(k) => format!("no. {} of the last generation", k + 1),
            };
            let value = |t: Trait| {
                run.individual(e.id)
                    .and_then(|i| i.get(t))
                    .map_or("-".to_string(), number)
            };
            let mut item = figure_item(
                &format!("{}, generation {}, {which}", run.label(), e.generation),
                &format!(
                    "id {}, {} modules; fitness {}, speed {}, balance {}",
                    e.id,
                    e.body.size(),
                    value(Trait::FITNESS),
                    value(Trait::SPEED),
                    value(BALANCE)
                ),
                &dir,
                &stem,
                out,
            );
            if let (Some(page), Item::Figure { links, .. }) = (pages.get(&(e.run, e.id)), &mut item)
            {
                links.push(("replay".to_string(), page.clone()));
            }
            items.push(item);
        }
        sections.push(Section {
            title: "Gallery".into(),
            intro: format!(
                "The fittest robot of every generation of every run, then the {} fittest of each run's last \
                 complete generation, in their start pose (core yellow, bricks blue, joints red with their \
                 hinge axes in black; the ground grid is one cell wide); \"replay\" opens the robot's \
                 evaluation simulated again, frame by frame.",
                crate::gallery::TOP_OF_LAST
            ),
            grid: true,
            items,
        });
    }

    // Trajectories.
    if let Some(t) = &options.trajectories {
        notes.extend(t.notes.iter().cloned());
        let lines = t
            .paths
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let run = &dataset.runs[p.choice.run];
                let stored = p.stored_speed.map_or_else(|| "none".to_string(), number);
                plots::TrajectoryLine {
                    label: format!(
                        "{}, generation {}, #{}: {} cm/s (stored {stored})",
                        run.label(),
                        p.choice.generation,
                        p.choice.id,
                        number(p.speed)
                    ),
                    colour: plots::TEN[k % plots::TEN.len()],
                    points: p.points.iter().map(|q| (q[0], q[1])).collect(),
                }
            })
            .collect();
        figures.push((
            AnyFigure::Trajectory(plots::TrajectoryFigure {
                title: "The core's path of the best robots".into(),
                lines,
            }),
            "trajectories".into(),
        ));
        let mut explanation = format!(
            "The core's x-y position at every pose sample of a new simulation of the fittest robot of each \
             run's last complete generation (the fittest {} of them when there are more runs), from its \
             stored genotype with its experiment's settings and this build's physics; the legend gives the \
             speed of this simulation and the stored one, which differ only if the physics changed since.",
            crate::trajectory::MAX_ROBOTS
        );
        let differ = t
            .paths
            .iter()
            .filter(|p| p.stored_speed != Some(p.speed))
            .count();
        if !t.paths.is_empty() {
            explanation.push_str(&if differ == 0 {
                format!(
                    " All {} speeds equal the stored ones.",
                    t.paths.len()
                )
            } else {
                format!(
                    " {differ} of {} speeds differ from the stored ones: the physics changed since those \
                     runs.",
                    t.paths.len()
                )
            });
        }
        for n in &t.notes {
            explanation.push(' ');
            explanation.push_str(n);
        }
        sections.push(Section {
            title: "Trajectories".into(),
            intro: "Where the best robots go: paths on the ground, seen from above.".into(),
            grid: false,
            items: vec![figure_item(
                "Trajectories of the best robots",
                &explanation,
                &figures_dir,
                "trajectories",
                out,
            )],
        });
    }

    // Write everything.
    let mut table_files = Vec::new();
    for (shown, full) in &tables {
        let (md, csv) = shown.write(&tables_dir)?;
        if let Some(full) = full {
            write_file(&csv, &full.to_csv())?;
        }
        table_files.extend([md, csv]);
    }
    for c in &configs {
        let path = out.join(&c.path);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| AnalysisError::Write {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        write_file(&path, &c.text)?;
        table_files.push(path);
    }
    let figure_files = plots::save_all(&figures, &figures_dir, options.threads)?;
    let title = "Heritability report";
    let mut preface = vec![format!(
        "{} runs from {} database(s); encodings: {}; traits: {}.",
        dataset.runs.len(),
        {
            let mut s: Vec<_> = dataset.runs.iter().map(|r| &r.source).collect();
            s.sort();
            s.dedup();
            s.len()
        },
        encodings.join(", "),
        traits
            .iter()
            .map(|t| t.name())
            .collect::<Vec<_>>()
            .join(", ")
    )];
    preface.extend(notes.iter().cloned());
    let index = out.join("index.html");
    let md = out.join("report.md");
    write_file(&index, &html::render(title, &preface, &sections))?;
    write_file(&md, &markdown::render(title, &preface, &sections))?;
    Ok(ReportSummary {
        index,
        markdown: md,
        tables: table_files,
        figures: figure_files,
        pictures,
        replays,
        notes,
    })
}

/// The replay page of each gallery robot by (run, id), relative to the report directory.
type ReplayPages = std::collections::BTreeMap<(usize, i64), String>;

/// Simulates every robot of the gallery again (once each, on `threads` threads) and writes its replay page
/// into `out/replays/`; gives each page's path relative to `out` by (run, id), and a note for each robot
/// that cannot be replayed.
fn write_replays(
    dataset: &Dataset,
    gallery: &Gallery,
    out: &Path,
    threads: usize,
) -> Result<(ReplayPages, Vec<String>)> {
    use crate::replay::{self, Look, Replay};
    let dir = out.join("replays");
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
        path: dir.clone(),
        source,
    })?;
    let mut unique: Vec<&crate::gallery::Entry> = Vec::new();
    for e in &gallery.entries {
        if !unique.iter().any(|u| (u.run, u.id) == (e.run, e.id)) {
            unique.push(e);
        }
    }
    let look = Look {
        threads: 1,
        ..Look::default()
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(usize, i64, Result<String>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.clamp(1, unique.len().max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(e) = unique.get(k) else { break done };
                        let name = format!("run{}_id{}.html", e.run, e.id);
                        let written = Replay::of_stored(
                            &e.stored,
                            &dataset.runs[e.run].source,
                            replay::DEFAULT_FPS,
                        )
                        .and_then(|r| replay::write(&r, &look, &dir.join(&name)))
                        .map(|()| format!("replays/{name}"));
                        done.push((e.run, e.id, written));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    });
    let mut pages = ReplayPages::new();
    let mut notes = Vec::new();
    for (run, id, written) in results {
        match written {
            Ok(page) => {
                pages.insert((run, id), page);
            }
            // A page that cannot be written is the report's failure, like any other file.
            Err(e @ AnalysisError::Write { .. }) => return Err(e),
            Err(e) => notes.push(format!("The gallery has no replay of individual {id}: {e}")),
        }
    }
    Ok((pages, notes))
}

fn table_item(shown: &Table, explanation: &str, folded: bool) -> Item {
    Item::Table {
        shown: shown.clone(),
        explanation: explanation.to_string(),
        md: format!("tables/{}.md", shown.name),
        csv: format!("tables/{}.csv", shown.name),
        folded,
    }
}

fn figure_item(title: &str, explanation: &str, dir: &Path, stem: &str, out: &Path) -> Item {
    let files = FigureFiles {
        png: dir.join(format!("{stem}.png")),
        svg: dir.join(format!("{stem}.svg")),
    };
    let (png, svg) = relative(&files, out);
    Item::Figure {
        title: title.to_string(),
        explanation: explanation.to_string(),
        png,
        svg,
        pictures: Vec::new(),
        links: Vec::new(),
    }
}

/// The picture of a labelled scatter point with its values, drawn once per robot into `extremes/`
/// (`drawn` remembers the files of those already drawn, `pictures` collects every file written).
fn extreme_thumbnail(
    dataset: &Dataset,
    t: Trait,
    e: &Extreme,
    bodies: &Bodies,
    out: &Path,
    drawn: &mut std::collections::HashMap<(usize, i64), (String, String)>,
    pictures: &mut Vec<PathBuf>,
) -> Result<Thumbnail> {
    let run = &dataset.runs[e.run];
    let ends: Vec<&str> = e.ends.iter().map(|x| x.describe()).collect();
    let unit = t.unit().map_or_else(String::new, |u| format!(" {u}"));
    let caption = format!(
        "#{} ({}): {}; {t} {}{unit}, midparent {}{unit}",
        e.id,
        run.label(),
        ends.join(", "),
        number(e.offspring),
        number(e.midparent)
    );
    let files = match bodies.get(&run.source, e.id) {
        Some(Ok(body)) => match drawn.get(&(e.run, e.id)) {
            Some(files) => Some(files.clone()),
            None => {
                let dir = out.join("extremes");
                std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
                    path: dir.clone(),
                    source,
                })?;
                let scene = Scene::of_body(body);
                let small = Render {
                    size: 150,
                    ..Render::default()
                };
                let stem = format!("run{}_id{}", e.run, e.id);
                let mut rel = Vec::new();
                for ext in ["png", "svg"] {
                    let path = dir.join(format!("{stem}.{ext}"));
                    render::write_picture(&scene, &small, &path)?;
                    pictures.push(path);
                    rel.push(format!("extremes/{stem}.{ext}"));
                }
                let files = (rel[0].clone(), rel[1].clone());
                drawn.insert((e.run, e.id), files.clone());
                Some(files)
            }
        },
        Some(Err(why)) => {
            return Ok(Thumbnail {
                files: None,
                caption: format!("{caption} (cannot be drawn: {why})"),
            });
        }
        None => None,
    };
    Ok(Thumbnail { files, caption })
}

/// Notes on runs that are still being written or have failed evaluations.
fn data_notes(dataset: &Dataset) -> Vec<String> {
    let mut notes = Vec::new();
    for r in &dataset.runs {
        let complete = r.complete_generations();
        if complete < r.generations.len() {
            let last = r.generations.len() - 1;
            let left_out = if complete == last {
                "it is left out".to_string()
            } else {
                format!("generations {complete} to {last} are left out")
            };
            notes.push(format!(
                "{}: generation {complete} is not completely evaluated yet; {left_out}.",
                r.label()
            ));
        }
    }
    let mut engines: Vec<&str> = dataset
        .runs
        .iter()
        .filter_map(|r| r.engine.as_deref())
        .collect();
    engines.sort_unstable();
    engines.dedup();
    if engines.len() > 1 {
        notes.push(format!(
            "The runs come from {} simulation engines ({}; see the simulation engines table): their figures are \
             comparable only as far as those builds simulate alike.",
            engines.len(),
            engines.join(", ")
        ));
    }
    notes
}

fn runs_table(dataset: &Dataset) -> Table {
    let mut t = Table::new(
        "runs",
        "Runs",
        &[
            "database",
            "experiment",
            "encoding",
            "run",
            "seed",
            "population",
            "planned",
            "written",
            "complete",
            "ok",
            "failed",
            "pending",
            "finished",
        ],
    );
    for r in &dataset.runs {
        let (ok, failed, pending) = r.status_counts();
        t.push(vec![
            Cell::text(r.source.display().to_string()),
            Cell::text(&r.name),
            Cell::text(&r.encoding),
            Cell::int(r.run),
            Cell::text(r.seed.to_string()),
            Cell::int(r.population_size),
            Cell::int(r.generations_planned),
            Cell::int(r.generations.len() as i64),
            Cell::int(r.complete_generations() as i64),
            Cell::int(ok as i64),
            Cell::int(failed as i64),
            Cell::int(pending as i64),
            Cell::text(if r.finished { "yes" } else { "no" }),
        ]);
    }
    t
}

fn scatter(row: &HeritabilityRow, colour: plotters::style::RGBColor) -> Scatter {
    let points = row
        .pairs
        .pairs
        .iter()
        .map(|p| (p.midparent, p.offspring))
        .collect();
    let (line, fit_label) = match &row.value {
        Heritability::Defined(e) => {
            let ci = match &e.ci {
                Ok(ci) => format!(" [{}, {}]", number(ci.lower), number(ci.upper)),
                Err(_) => String::new(),
            };
            (
                Some((e.fit.intercept, e.fit.slope)),
                format!("fit: h² = {}{ci}", number(e.h2())),
            )
        }
        Heritability::Undefined(why) => (None, format!("h² undefined: {why}")),
    };
    Scatter {
        title: format!("{} — {}, generation 0 → 1", row.trait_, row.encoding),
        trait_label: row.trait_.label(),
        points,
        line,
        fit_label,
        colour,
        labels: Vec::new(),
    }
}

fn scatter_caption(row: &HeritabilityRow) -> String {
    let what = format!(
        "Offspring against midparent {} in the {} encoding",
        row.trait_, row.encoding
    );
    match &row.value {
        Heritability::Defined(e) => {
            let ci = match &e.ci {
                Ok(ci) => format!(
                    ", bootstrap CI [{}, {}]",
                    number(ci.lower),
                    number(ci.upper)
                ),
                Err(why) => format!(" (no interval: {why})"),
            };
            format!(
                "{what}: h² = {}{ci}, n = {} pairs.",
                number(e.h2()),
                e.fit.n
            )
        }
        Heritability::Undefined(why) => format!("{what}: h² undefined ({why})."),
    }
}

fn fitness_histogram(
    dataset: &Dataset,
    encodings: &[String],
    colour_of: &dyn Fn(&str) -> plotters::style::RGBColor,
) -> Histogram {
    let unit = dataset.fitness_unit();
    let panels = encodings
        .iter()
        .map(|e| {
            let mut values = Vec::new();
            let mut failed = 0;
            for r in dataset.runs_of(e).filter(|r| r.complete_generations() > 0) {
                for i in &r.generations[0] {
                    match i.get(Trait::FITNESS) {
                        Some(v) => values.push(v),
                        None => failed += 1,
                    }
                }
            }
            let median = crate::stats::summary::median(&values).map_or_else(|| "—".into(), number);
            HistogramPanel {
                title: format!(
                    "{e}: n = {}, median {median}{}, {failed} without a fitness",
                    values.len(),
                    unit.map_or_else(String::new, |u| format!(" {u}"))
                ),
                values,
                colour: colour_of(e),
            }
        })
        .collect();
    Histogram {
        x_label: match unit {
            Some(u) => format!("fitness ({u})"),
            None => Trait::FITNESS.label(),
        },
        panels,
    }
}

fn series_figure(
    t: Trait,
    series: &[EncodingSeries],
    colour_of: &dyn Fn(&str) -> plotters::style::RGBColor,
) -> BandFigure {
    let panels = Metric::ALL
        .iter()
        .map(|&m| Panel {
            title: m.title(t),
            x_label: if m == Metric::Heritability {
                "parent generation g".into()
            } else {
                "generation".into()
            },
            y_label: match m {
                Metric::Heritability => "h² (slope)".into(),
                Metric::Diversity => {
                    format!("mean |difference| ({})", t.unit().unwrap_or("trait units"))
                }
                Metric::Increment => format!("Δ median ({})", t.unit().unwrap_or("trait units")),
                Metric::Median => t.label(),
            },
            lines: series
                .iter()
                .map(|s| Line {
                    label: format!(
                        "{} ({} run{})",
                        s.encoding,
                        s.runs,
                        if s.runs == 1 { "" } else { "s" }
                    ),
                    colour: colour_of(&s.encoding),
                    bands: s.get(m).clone(),
                })
                .collect(),
            zero_line: matches!(m, Metric::Increment | Metric::Heritability),
        })
        .collect();
    BandFigure {
        title: Some(format!("{t} over generations")),
        panels,
        columns: 2,
        panel_size: (620, 400),
    }
}

fn breeder_figure(summary: &[breeder::BreederSummary]) -> BandFigure {
    let quantities = [
        (
            "selection differential S",
            plotters::style::RGBColor(90, 90, 90),
        ),
        (
            "predicted R = h² S",
            plotters::style::RGBColor(31, 119, 180),
        ),
        ("realised R", plotters::style::RGBColor(214, 39, 40)),
    ];
    let panels = summary
        .iter()
        .map(|s| Panel {
            title: format!("breeder's equation, {} encoding", s.encoding),
            x_label: "parent generation g".into(),
            y_label: "fitness difference (cm/s)".into(),
            lines: quantities
                .iter()
                .enumerate()
                .map(|(k, (label, colour))| Line {
                    label: label.to_string(),
                    colour: *colour,
                    bands: s.generations.iter().map(|g| g[k]).collect(),
                })
                .collect(),
            zero_line: true,
        })
        .collect();
    BandFigure {
        title: None,
        panels,
        columns: 1,
        panel_size: (900, 420),
    }
}
