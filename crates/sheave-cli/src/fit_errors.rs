//! `sheave fit-errors --robot R --data D [--bin 1.0] [--degree N] -o DIR [--plots]`.

use sheave_estimate::Dataset;
use sheave_identify::{
    ChannelModels, KINDS, Options, check_finite, error_samples, identify, model_files, table1,
};
use sheave_model::{Location, Robot};
use std::path::Path;

/// Arguments of `sheave fit-errors`.
#[derive(clap::Args, Debug)]
pub struct FitErrorsArgs {
    /// Robot description (TOML).
    #[arg(long)]
    pub robot: String,
    /// Dataset with measurements, tensions and ground truth `gt_*` (CSV).
    #[arg(long)]
    pub data: String,
    /// Tension bin width (N).
    #[arg(long, default_value_t = 1.0)]
    pub bin: f64,
    /// Degree of the polynomial model.
    #[arg(long, default_value_t = 2)]
    pub degree: usize,
    /// Output folder for constant.toml, linear.toml, inverse.toml, polynomial.toml.
    #[arg(short = 'o', long = "output")]
    pub output: String,
    /// Also write an SVG plot per cable and channel into OUTPUT/plots.
    #[arg(long)]
    pub plots: bool,
}

/// Runs the subcommand.
pub fn run(a: &FitErrorsArgs) -> Result<(), String> {
    if !(a.bin.is_finite() && a.bin > 0.0) {
        return Err(format!(
            "--bin {} must be a positive width in N (the paper uses 1)",
            a.bin
        ));
    }
    if a.degree > 8 {
        return Err(format!(
            "--degree {} is too high for a stable envelope fit; use 0 to 8",
            a.degree
        ));
    }
    let mut outputs = crate::io::Outputs::new();
    outputs.input(&a.robot).input(&a.data);
    outputs.dir(&a.output)?;
    for kind in KINDS {
        outputs.output(Path::new(&a.output).join(format!("{kind}.toml")))?;
    }
    let robot = Robot::load(&a.robot).map_err(|e| e.to_string())?;
    let data = Dataset::load(&a.data).map_err(|e| e.to_string())?;
    if data.len() < 10 {
        return Err(format!(
            "{}: {} samples are too few to identify error models; log at least a few hundred",
            a.data,
            data.len()
        ));
    }
    let rows: Vec<usize> = (0..data.len()).collect();
    let opt = Options {
        bin: a.bin,
        degree: a.degree,
    };
    let models = identify(
        error_samples(&robot, &data, &rows).map_err(|e| e.to_string())?,
        &opt,
    );
    check_finite(&models).map_err(|e| e.at(Location::table(&a.data, 0, None, None)).to_string())?;
    if models.is_empty() {
        return Err(format!(
            "{}: no l_<i>, sigma_<i>, roll, pitch or yaw columns to identify",
            a.data
        ));
    }
    for (name, text) in
        model_files(&robot, &models, &opt, &a.data, a.plots).map_err(|e| e.to_string())?
    {
        outputs.stage(Path::new(&a.output).join(name), text)?;
    }
    outputs.commit()?;
    out!("{}", table1(&models));
    print_quality(&models)?;
    let plots = Path::new(&a.output).join("plots");
    outln!(
        "wrote {} model files to {}{}",
        KINDS.len(),
        a.output,
        if a.plots {
            format!(" (plots in {})", plots.display())
        } else {
            String::new()
        }
    );
    Ok(())
}

/// Prints RMSE, R^2 and samples per bin of every fit.
pub fn print_quality(models: &[ChannelModels]) -> Result<(), String> {
    outln!("fit quality on the bin peaks (RMSE in SI units):");
    for m in models {
        let Some(b) = &m.bins else { continue };
        let (mn, mx) = (
            b.count.iter().min().unwrap_or(&0),
            b.count.iter().max().unwrap_or(&0),
        );
        let mean = b.count.iter().sum::<usize>() as f64 / b.count.len().max(1) as f64;
        let f = |x: &Option<sheave_identify::fit::Fit>| {
            x.as_ref()
                .map(|f| format!("RMSE {:.2e} R^2 {:.3}", f.rmse, f.r2))
                .unwrap_or_else(|| "-".into())
        };
        outln!(
            "  {:<8} bins {:>4} (samples per bin min {mn}, mean {mean:.0}, max {mx}); linear {}; inverse {}; polynomial {}",
            m.samples.label,
            b.tau.len(),
            f(&m.linear),
            f(&m.inverse),
            f(&m.polynomial)
        );
        for note in [&m.linear, &m.inverse]
            .into_iter()
            .flatten()
            .filter_map(|f| f.note.as_ref())
        {
            outln!("    note: {note}");
        }
    }
    Ok(())
}
