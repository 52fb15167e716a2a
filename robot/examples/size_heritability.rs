//! Why the tree encoding's heritability of body size comes out above 1: the regression slope of child
//! size (number of modules) on midparent size, for one generation bred from a random generation 0, with
//! each variation operator isolated.
//!
//! `cargo run --release -p robot --example size_heritability -- [--parents 2000] [--children 20000] [--seed 1]`
//! `cargo run --release -p robot --example size_heritability -- --parents 24 --children 24 --replicates 1000`
//! (the second: how far the full default's slope strays between replicates at a small run's size).
//!
//! Generation 0 is `TreeGenome::random` with the paper's `TreeParams` (streams: genesis, generation 0).
//! Parents are paired **at random** (two distinct genomes, uniformly): size is a morphological trait, so
//! the operators alone decide how it is inherited and selection on speed is not needed to study them.
//! One extra line pairs parents by size-2 tournaments on size (the larger wins), to show that selecting
//! parents does not change the slope. A child is bred as `TreeEncoding::breed` breeds it: crossover of
//! parent A with parent B, then mutation, each from its own stream (crossover / mutation, generation 1,
//! the child's position); "no crossover" variants mutate a copy of A. Every variant uses the same
//! parents and streams. Slopes are ordinary least squares with the analytic standard error (children
//! that share a parent are treated as independent, so the error is slightly optimistic).
//!
//! Because A and B are independent draws with equal variance, slope(child on midparent) equals
//! slope(child on A) + slope(child on B) up to sampling noise: a clone of A scores exactly 1, and what
//! the operators add or remove is measured by how the change (child − A) grows with A and with B.

mod common;

use clap::Parser;
use common::{Bred, mean, ols};
use rand::RngExt;
use robot::body::Node;
use robot::rng::{Purpose, stream};
use robot::tree::Gene;
use robot::{TreeGenome, TreeParams};

/// Slope of child size on midparent size, per variation operator, for the tree encoding.
#[derive(Parser)]
struct Args {
    /// Genomes in generation 0.
    #[arg(long, default_value_t = 2000)]
    parents: u64,
    /// Children bred (each from its own random pair).
    #[arg(long, default_value_t = 20_000)]
    children: u64,
    /// Experiment seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Instead of the table: this many independent replicates (seeds seed, seed + 1, ...) of the full
    /// default, to show how far a slope strays at small sizes (e.g. `--parents 24 --children 24`).
    #[arg(long, default_value_t = 0)]
    replicates: u64,
}

/// How parents are paired.
#[derive(Clone, Copy, PartialEq)]
enum Pairing {
    /// Two distinct genomes, uniformly.
    Random,
    /// Size-2 tournaments on size: the larger body wins.
    SizeTournament,
    /// Size-2 tournaments on a fitness drawn independently of the body (a stand-in for speed that
    /// only makes some parents breed more often than others, as selection does).
    NoiseTournament,
}

/// One breeding setup.
struct Variant {
    name: &'static str,
    crossover: bool,
    params: TreeParams,
    pairing: Pairing,
}

/// Sizes of every non-core subtree, and the number of slots (occupied or free) of the whole body.
fn subtree_sizes(root: &Node<Gene>) -> (Vec<usize>, usize) {
    fn walk(node: &Node<Gene>, out: &mut Vec<usize>, slots: &mut usize) -> usize {
        *slots += node.kind.slots().len();
        let s = 1 + node
            .children()
            .map(|(_, c)| walk(c, out, slots))
            .sum::<usize>();
        out.push(s);
        s
    }
    let (mut out, mut slots) = (Vec::new(), 0);
    walk(root, &mut out, &mut slots);
    out.pop(); // the core's own subtree is the whole body
    (out, slots)
}

/// Breeds `children` children of `gen0` as `TreeEncoding::breed` does (crossover, then mutation).
fn breed(gen0: &[TreeGenome], var: &Variant, seed: u64, children: u64) -> Bred {
    let n = gen0.len() as u64;
    let size_of = |i: u64| gen0[i as usize].root.size() as f64;
    let fitness = |i: u64| stream(seed, Purpose::Simulation, 0, i).random::<f64>();
    let score = |i: u64| match var.pairing {
        Pairing::NoiseTournament => fitness(i),
        _ => size_of(i),
    };
    let mut out = Bred::default();
    for j in 0..children {
        let mut pick = stream(seed, Purpose::Selection, 1, j);
        let mut draw = |exclude: Option<u64>| loop {
            let c = pick.random_range(0..n);
            if Some(c) == exclude {
                continue;
            }
            if var.pairing == Pairing::Random {
                break c;
            }
            let d = pick.random_range(0..n);
            if d == c || Some(d) == exclude {
                continue;
            }
            break if score(d) > score(c) { d } else { c };
        };
        let a = draw(None);
        let b = draw(Some(a));
        let (pa, pb) = (&gen0[a as usize], &gen0[b as usize]);
        let mut cross = stream(seed, Purpose::Crossover, 1, j);
        let mut mutate = stream(seed, Purpose::Mutation, 1, j);
        let child = if var.crossover {
            pa.crossover(pb, &var.params, &mut cross)
        } else {
            pa.clone()
        }
        .mutate(&var.params, &mut mutate);
        out.push(size_of(a), size_of(b), child.root.size() as f64);
    }
    out
}

/// The 95% percentile interval of the slope over 1000 resamples of the pairs (as the analysis does).
fn bootstrap_interval(x: &[f64], y: &[f64], seed: u64) -> (f64, f64) {
    let mut rng = stream(seed, Purpose::Bootstrap, 0, 0);
    let n = x.len();
    let mut slopes: Vec<f64> = (0..1000)
        .filter_map(|_| {
            let idx: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            let xs: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
            let ys: Vec<f64> = idx.iter().map(|&i| y[i]).collect();
            let s = ols(&xs, &ys).0;
            s.is_finite().then_some(s)
        })
        .collect();
    slopes.sort_by(f64::total_cmp);
    let q = |p: f64| slopes[((slopes.len() - 1) as f64 * p).round() as usize];
    (q(0.025), q(0.975))
}

/// Replicates of the full default at the given sizes: the spread of the midparent slope.
fn replicates(args: &Args) {
    let base = TreeParams::default();
    println!(
        "\n{} replicates of the full default, {} random genomes in generation 0, {} children each:",
        args.replicates, args.parents, args.children
    );
    for (label, pairing) in [
        ("random pairs", Pairing::Random),
        (
            "tournaments on a size-blind fitness",
            Pairing::NoiseTournament,
        ),
    ] {
        let var = Variant {
            name: label,
            crossover: true,
            params: base.clone(),
            pairing,
        };
        let (mut slopes, mut above, mut below) = (Vec::new(), 0, 0);
        for r in 0..args.replicates {
            let seed = args.seed + r;
            let gen0: Vec<TreeGenome> = (0..args.parents)
                .map(|i| TreeGenome::random(&base, &mut stream(seed, Purpose::Genesis, 0, i)))
                .collect();
            let b = breed(&gen0, &var, seed, args.children);
            let s = ols(&b.mid, &b.y).0;
            if !s.is_finite() {
                continue;
            }
            let (lo, hi) = bootstrap_interval(&b.mid, &b.y, seed);
            above += usize::from(lo > 1.0);
            below += usize::from(hi < 1.0);
            slopes.push(s);
        }
        slopes.sort_by(f64::total_cmp);
        let k = slopes.len() as f64;
        let m = mean(&slopes);
        let sd = (slopes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
        let q = |p: f64| slopes[((k - 1.0) * p).round() as usize];
        let share = |t: f64| 100.0 * slopes.iter().filter(|&&s| s >= t).count() as f64 / k;
        println!(
            "  {label:<36} slope mean {m:.3}, sd {sd:.3}, 5/50/95% {:.2} / {:.2} / {:.2}; \
             >= 1.2 in {:.1}%, >= 1.39 in {:.1}%; 95% bootstrap CI above 1 in {:.1}%, below 1 in {:.1}%",
            q(0.05),
            q(0.5),
            q(0.95),
            share(1.2),
            share(1.39),
            100.0 * above as f64 / k,
            100.0 * below as f64 / k,
        );
    }
}

fn main() {
    let args = Args::parse();
    let base = TreeParams::default();
    let gen0: Vec<TreeGenome> = (0..args.parents)
        .map(|i| TreeGenome::random(&base, &mut stream(args.seed, Purpose::Genesis, 0, i)))
        .collect();
    describe_generation_0(&gen0, &base, &args);
    crossover_proposals(&gen0);
    if args.replicates > 0 {
        replicates(&args);
        return;
    }
    slopes_by_variant(&gen0, &variants(&base), &base, &args);
}

/// Generation 0's sizes against the size bounds.
fn describe_generation_0(gen0: &[TreeGenome], base: &TreeParams, args: &Args) {
    let sizes: Vec<f64> = gen0.iter().map(|g| g.root.size() as f64).collect();
    let m = mean(&sizes);
    let sd =
        (sizes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (sizes.len() as f64 - 1.0)).sqrt();
    let (lo, hi) = (base.min_modules as f64, base.max_modules as f64);
    println!(
        "Generation 0: {} random genomes (paper TreeParams, seed {}): size mean {m:.2}, sd {sd:.2}, \
         min {}, max {}; {:.1}% below min_modules = {}, {} at max_modules = {}",
        args.parents,
        args.seed,
        sizes.iter().copied().fold(f64::INFINITY, f64::min),
        sizes.iter().copied().fold(0.0, f64::max),
        100.0 * sizes.iter().filter(|&&s| s < lo).count() as f64 / sizes.len() as f64,
        base.min_modules,
        sizes.iter().filter(|&&s| s == hi).count(),
        base.max_modules,
    );
}

/// What crossover proposes, before the size window and the fit check: the copied subtree of B is a
/// uniform non-core subtree; the replaced content of A is that of a uniform slot (0 when free).
fn crossover_proposals(gen0: &[TreeGenome]) {
    let sizes: Vec<f64> = gen0.iter().map(|g| g.root.size() as f64).collect();
    let (mut donated, mut replaced) = (Vec::new(), Vec::new());
    for g in gen0 {
        let (subs, slots) = subtree_sizes(&g.root);
        let total = subs.iter().sum::<usize>() as f64;
        donated.push(if subs.is_empty() {
            0.0
        } else {
            total / subs.len() as f64
        });
        // Each non-core subtree is the content of exactly one slot.
        replaced.push(total / slots as f64);
    }
    let (bd, bd_se) = ols(&sizes, &donated);
    let (br, br_se) = ols(&sizes, &replaced);
    println!(
        "\nCrossover proposals over generation 0 (mean over a body's choices, regressed on its size):\n  \
         size of a random non-core subtree of B : mean {:.2}, slope on |B| {bd:.3} ± {bd_se:.3}\n  \
         content of a random slot of A          : mean {:.2}, slope on |A| {br:.3} ± {br_se:.3}\n  \
         -> crossover alone should give a slope near 1 + {bd:.3} - {br:.3} = {:.3} (before bounds and retries)",
        mean(&donated),
        mean(&replaced),
        1.0 + bd - br,
    );
}

/// Every operator alone and in combination with crossover, the full default with and without the size
/// bounds, and the full default under two kinds of tournament.
fn variants(base: &TreeParams) -> Vec<Variant> {
    let only = |d: f64, a: f64, u: f64, s: f64| TreeParams {
        p_delete_subtree: d,
        p_add_module: a,
        p_duplicate_subtree: u,
        p_swap_subtrees: s,
        ..base.clone()
    };
    let none = only(0.0, 0.0, 0.0, 0.0);
    let unbounded = TreeParams {
        min_modules: 1,
        max_modules: robot::genotype::MAX_DECODE_MODULES,
        ..base.clone()
    };
    let v = |name, crossover, params, pairing| Variant {
        name,
        crossover,
        params,
        pairing,
    };
    use Pairing::{NoiseTournament, Random, SizeTournament};
    vec![
        v("clone of A (nothing)", false, none.clone(), Random),
        v("crossover only", true, none.clone(), Random),
        v(
            "crossover only, no bounds",
            true,
            TreeParams {
                p_delete_subtree: 0.0,
                p_add_module: 0.0,
                p_duplicate_subtree: 0.0,
                p_swap_subtrees: 0.0,
                ..unbounded.clone()
            },
            Random,
        ),
        v("delete only", false, only(0.2, 0.0, 0.0, 0.0), Random),
        v("add only", false, only(0.0, 0.2, 0.0, 0.0), Random),
        v("duplicate only", false, only(0.0, 0.0, 0.2, 0.0), Random),
        v("swap only", false, only(0.0, 0.0, 0.0, 0.2), Random),
        v("all four mutations", false, base.clone(), Random),
        v("crossover + delete", true, only(0.2, 0.0, 0.0, 0.0), Random),
        v("crossover + add", true, only(0.0, 0.2, 0.0, 0.0), Random),
        v(
            "crossover + duplicate",
            true,
            only(0.0, 0.0, 0.2, 0.0),
            Random,
        ),
        v("crossover + swap", true, only(0.0, 0.0, 0.0, 0.2), Random),
        v("full default", true, base.clone(), Random),
        v("full default, no bounds", true, unbounded, Random),
        v(
            "full default, blind tournaments",
            true,
            base.clone(),
            NoiseTournament,
        ),
        v(
            "full default, size tournaments",
            true,
            base.clone(),
            SizeTournament,
        ),
    ]
}

/// For each variant, the slope of child size on midparent, on A alone and on B alone, the mean size change
/// and how often the bounds bite.
fn slopes_by_variant(gen0: &[TreeGenome], variants: &[Variant], base: &TreeParams, args: &Args) {
    let (lo, hi) = (base.min_modules as f64, base.max_modules as f64);
    println!(
        "\n{} children per variant. Slopes of child size on midparent, on A alone, on B alone (± se);\n\
         d = mean(child - A); bounds: children at min_modules, below it, at max_modules.\n",
        args.children
    );
    println!(
        "{:<32} {:>15} {:>15} {:>15} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "variant", "midparent", "on A", "on B", "A+B", "d", "@min", "<min", "@max"
    );
    for var in variants {
        let b = breed(gen0, var, args.seed, args.children);
        let (sm, sm_se) = ols(&b.mid, &b.y);
        let (sa, sa_se) = ols(&b.xa, &b.y);
        let (sb, sb_se) = ols(&b.xb, &b.y);
        let pct = |k: usize| 100.0 * k as f64 / b.y.len() as f64;
        let count = |f: &dyn Fn(f64) -> bool| pct(b.y.iter().filter(|&&s| f(s)).count());
        println!(
            "{:<32} {:>7.3} ± {:.3} {:>7.3} ± {:.3} {:>7.3} ± {:.3} {:>6.3} {:>+6.2} {:>5.1}% {:>5.1}% {:>5.1}%",
            var.name,
            sm,
            sm_se,
            sa,
            sa_se,
            sb,
            sb_se,
            sa + sb,
            mean(&b.y) - mean(&b.xa),
            count(&|s| s == lo),
            count(&|s| s < lo),
            count(&|s| s == hi),
        );
    }
}
