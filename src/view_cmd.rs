//! `furbake view`: the viewer's command line, converted into the library's plain
//! [`ViewOptions`] (no library depends on clap), and its run.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use furbake_viewer::{BlendMode, FinMode, MotionMode, ViewOptions};

#[derive(Debug, Clone, clap::Args)]
pub struct ViewArgs {
    /// Baked file (.glb / .gltf), or `demo:sphere` / `demo:cube` to bake a demo mesh first.
    pub file: PathBuf,

    /// Render offscreen to this PNG and exit (no window, no display needed).
    #[arg(long, value_name = "PNG")]
    pub screenshot: Option<PathBuf>,

    /// Image or window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x768", value_parser = parse_size)]
    pub size: (u32, u32),

    /// Time in seconds at which to take the screenshot (drives --motion).
    #[arg(long, default_value_t = 0.0)]
    pub time: f32,

    /// Camera as azimuth,elevation[,distance]: degrees around and above the model, distance
    /// in mesh units (default frames the model).
    #[arg(long, value_name = "AZ,EL[,DIST]", value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<(f32, f32, Option<f32>)>,

    /// Light direction as azimuth,elevation in degrees (azimuth 0 = from the default camera
    /// side at azimuth 0).
    #[arg(long, value_name = "AZ,EL", value_parser = parse_pair, allow_hyphen_values = true)]
    pub light: Option<(f32, f32)>,

    /// Override a shader parameter: NAME=VALUE, vec3 as NAME=x,y,z (names: FORMAT.md
    /// shader_defaults). Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,

    /// How the object moves; the fur lags behind through a spring-damper.
    #[arg(long, default_value = "none", value_parser = choice(&MotionMode::CHOICES))]
    pub motion: MotionMode,

    /// A fixed object velocity x,y,z (mesh units / s) instead of --motion's.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub velocity: Option<[f32; 3]>,

    /// Fur transparency: blend (the technique's), alpha-test, or a2c (alpha to coverage, 4x MSAA).
    #[arg(long, default_value = "blend", value_parser = choice(&BlendMode::CHOICES))]
    pub blend: BlendMode,

    /// Bend strands about their roots so they keep their length, instead of adding the
    /// technique's gravity / movement offset to the shells (which stretches them).
    #[arg(long)]
    pub preserve_length: bool,

    /// Exposure multiplier before tone mapping.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,

    /// A uniform sky of this linear radiance r,g,b instead of the default gradient (the
    /// ambient every direction sees; an engine's constant ambient light, for comparisons).
    #[arg(long, value_name = "R,G,B", value_parser = parse_vec3)]
    pub sky: Option<[f32; 3]>,

    /// With --screenshot: write K numbered PNGs (NAME_000.png ...) around the model.
    #[arg(long, value_name = "K")]
    pub turntable: Option<u32>,

    /// Play this animation of a skinned file (its name, or its index); `none` shows the rest
    /// pose. Default: the file's first animation. --time is the time into it (it loops).
    #[arg(long, value_name = "NAME")]
    pub animation: Option<String>,

    /// Always draw this level of detail (FORMAT.md "Levels of detail") instead of choosing
    /// by on-screen size.
    #[arg(long, value_name = "N")]
    pub lod: Option<u32>,

    /// Fins: on (near silhouettes), off, or only (a debug view of the fins alone).
    #[arg(long, default_value = "on", value_parser = choice(&FinMode::CHOICES))]
    pub fins: FinMode,

    /// Exponent k of the fin weight (1 - |V.N|)^k: larger keeps fins nearer the silhouette.
    #[arg(long, default_value_t = ViewOptions::DEFAULT_FIN_POWER)]
    pub fin_power: f32,

    /// Windowed mode: close after this many seconds (smoke tests).
    #[arg(long, value_name = "SECONDS")]
    pub quit_after: Option<f32>,
}

pub fn run(args: &ViewArgs) -> anyhow::Result<ExitCode> {
    furbake_viewer::run(&args.clone().into())?;
    Ok(ExitCode::SUCCESS)
}

impl From<ViewArgs> for ViewOptions {
    fn from(a: ViewArgs) -> ViewOptions {
        ViewOptions {
            file: a.file,
            screenshot: a.screenshot,
            size: a.size,
            time: a.time,
            camera: a.camera,
            light: a.light,
            set: a.set,
            motion: a.motion,
            velocity: a.velocity.map(Into::into),
            blend: a.blend,
            preserve_length: a.preserve_length,
            exposure: a.exposure,
            sky: a.sky.map(Into::into),
            turntable: a.turntable,
            animation: a.animation,
            lod: a.lod,
            fins: a.fins,
            fin_power: a.fin_power,
            quit_after: a.quit_after,
        }
    }
}

/// A value parser for one of a library enum's `CHOICES` (value, name, help).
fn choice<T: Copy + Send + Sync + 'static>(
    table: &'static [(T, &'static str, &'static str)],
) -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(
        table
            .iter()
            .map(|&(_, name, help)| PossibleValue::new(name).help(help)),
    )
    .map(move |name| {
        table
            .iter()
            .find(|(_, n, _)| *n == name)
            .expect("clap accepted one of the names")
            .0
    })
}

fn floats(s: &str, min: usize, max: usize) -> Result<Vec<f32>, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .map_err(|_| format!("`{p}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() < min || v.len() > max {
        return Err(format!(
            "expected {min}..={max} comma-separated numbers, got {}",
            v.len()
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err("numbers must be finite".into());
    }
    Ok(v)
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width `{w}`"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height `{h}`"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("size {w}x{h} must be within 1..=16384 each way"));
    }
    Ok((w, h))
}

pub fn parse_camera(s: &str) -> Result<(f32, f32, Option<f32>), String> {
    let v = floats(s, 2, 3)?;
    if let Some(&d) = v.get(2) {
        if d <= 0.0 {
            return Err(format!("camera distance {d} must be positive"));
        }
    }
    Ok((v[0], v[1], v.get(2).copied()))
}

pub fn parse_pair(s: &str) -> Result<(f32, f32), String> {
    let v = floats(s, 2, 2)?;
    Ok((v[0], v[1]))
}

pub fn parse_vec3(s: &str) -> Result<[f32; 3], String> {
    let v = floats(s, 3, 3)?;
    Ok([v[0], v[1], v[2]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        view: ViewArgs,
    }

    fn parse(args: &[&str]) -> ViewOptions {
        Cli::try_parse_from(args).unwrap().view.into()
    }

    #[test]
    fn parses_the_documented_command_line() {
        let v = parse(&[
            "view",
            "fur.glb",
            "--screenshot",
            "out.png",
            "--size",
            "256x128",
            "--time",
            "1.5",
            "--camera",
            "-30,10,4",
            "--set",
            "gravity_force=0.1",
            "--set",
            "base_colour=1,0.5,0.2",
            "--motion",
            "demo",
            "--blend",
            "a2c",
            "--turntable",
            "8",
            "--animation",
            "Walk",
            "--lod",
            "1",
            "--fins",
            "only",
            "--sky",
            "0.2,0.3,0.4",
        ]);
        assert_eq!(v.size, (256, 128));
        assert_eq!(v.sky.map(|c| c.to_array()), Some([0.2, 0.3, 0.4]));
        assert_eq!(v.camera, Some((-30.0, 10.0, Some(4.0))));
        assert_eq!(v.set.len(), 2);
        assert_eq!(v.motion, MotionMode::Demo);
        assert_eq!(v.blend, BlendMode::A2c);
        assert_eq!(v.turntable, Some(8));
        assert_eq!(v.animation.as_deref(), Some("Walk"));
        assert_eq!(v.lod, Some(1));
        assert_eq!(v.fins, FinMode::Only);
        assert_eq!(
            parse(&["view", "f", "--blend", "alpha-test"]).blend,
            BlendMode::AlphaTest
        );
        assert_eq!(
            parse(&["view", "f", "--motion", "orbit"]).motion,
            MotionMode::Orbit
        );
        assert_eq!(parse(&["view", "f", "--fins", "off"]).fins, FinMode::Off);
        assert!(Cli::try_parse_from(["view", "f", "--blend", "additive"]).is_err());
    }

    #[test]
    fn the_defaults_are_the_librarys() {
        assert_eq!(parse(&["view", "f.glb"]), ViewOptions::new("f.glb"));
    }

    #[test]
    fn rejects_bad_values_with_reasons() {
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("10by10").is_err());
        assert!(parse_camera("1").unwrap_err().contains("expected"));
        assert!(parse_camera("1,2,-3").unwrap_err().contains("positive"));
        assert!(parse_vec3("1,2,x").unwrap_err().contains("`x`"));
        assert!(parse_vec3("1,2,inf").is_err());
    }
}
