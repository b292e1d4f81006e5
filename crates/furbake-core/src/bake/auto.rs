//! `--shells auto`: the smallest shell count whose spacing on screen stays within a gap limit.
//! Shells separate into visible sheets once the gap between neighbouring shells, seen side-on,
//! grows past a pixel or two; the fur's on-screen length over the limit is the count.
//!
//! The limit is calibrated on `furbake study` (docs/study.md): in every view of the study the
//! count reaches the authored look, its FLIP within 1.15x of the authored (reference) shell
//! count's.

use crate::format::MAX_SHELLS;
use crate::params::{AutoTarget, FurOnScreen, Shells};

/// Gap between neighbouring shells on screen (px) that `auto` allows by default. With each
/// shell at its slab's opacity, and a strands shell integrating its slab along the view ray,
/// the look no longer changes much with N; what a close-up still shows is the sheets'
/// spacing. In the study's close-up views (fur 32–82 px on screen) a 2-px gap keeps FLIP
/// within 1.15x of the authored 32 shells' (docs/study.md, "`--shells auto`").
pub const DEFAULT_MAX_GAP_PX: f32 = 2.0;
/// The fewest shells `auto` picks. Where the fur spans only a few pixels the gap rule alone
/// would pick a handful, but the strands' taper still needs layers: in the study's
/// whole-object views (fur 5–7 px on screen) 16 shells err at most 1.05x the authored 32
/// shells' and 8 shells 1.24–1.29x.
pub const MIN_AUTO_SHELLS: u32 = 16;

pub use crate::params::ViewAssumption;

/// The chosen count and the reason, for the user.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoShells {
    pub shells: u32,
    pub fur_px: f32,
    pub max_gap_px: f32,
    pub reason: String,
}

pub fn auto_shells(fur_px: f32, max_gap_px: f32) -> AutoShells {
    let wanted = (fur_px / max_gap_px.max(1e-3)).ceil();
    let shells = (wanted.clamp(MIN_AUTO_SHELLS as f32, MAX_SHELLS as f32)) as u32;
    let reason = if wanted > MAX_SHELLS as f32 {
        format!("fur spans {fur_px:.1} px; {wanted} shells would keep gaps under {max_gap_px} px, capped at {MAX_SHELLS}")
    } else if wanted < MIN_AUTO_SHELLS as f32 {
        format!("fur spans {fur_px:.1} px; {MIN_AUTO_SHELLS} shells is the fewest auto picks: the strands' taper needs them (docs/study.md)")
    } else {
        format!("fur spans {fur_px:.1} px on screen; {shells} shells keep the gap between shells under {max_gap_px} px")
    };
    AutoShells {
        shells,
        fur_px,
        max_gap_px,
        reason,
    }
}

/// Resolve [`Shells`] for fur `length` mesh units long: the count, and for `auto` the note
/// that says what it chose and what it assumed.
pub fn resolve(shells: Shells, length: f32) -> (u32, Option<String>) {
    let AutoTarget { fur, max_gap_px } = match shells {
        Shells::Fixed(n) => return (n, None),
        Shells::Auto(a) => a,
    };
    let (fur_px, assumed) = match fur {
        FurOnScreen::Pixels(px) => (px, format!("--target-px {px}")),
        FurOnScreen::View(v) => (
            v.pixels(length),
            format!(
                "fur {length:.4} units seen side-on from {} units, {}° vertical fov, {} px high",
                v.distance, v.vertical_fov_deg, v.resolution_px
            ),
        ),
    };
    let choice = auto_shells(fur_px, max_gap_px);
    let note = format!(
        "--shells auto chose {} ({}; assuming {assumed})",
        choice.shells, choice.reason
    );
    (choice.shells, Some(note))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_stays_within_the_limit() {
        for px in [3.0, 10.0, 31.5, 46.0, 100.0, 1000.0] {
            let a = auto_shells(px, 1.0);
            if a.shells < MAX_SHELLS && a.shells > MIN_AUTO_SHELLS {
                assert!(px / a.shells as f32 <= 1.0, "{px}: {}", a.shells);
                assert!(
                    px / (a.shells - 1) as f32 > 1.0,
                    "{px}: {} is not the smallest",
                    a.shells
                );
            }
        }
        assert_eq!(auto_shells(1000.0, 1.0).shells, MAX_SHELLS);
        assert_eq!(auto_shells(0.5, 1.0).shells, MIN_AUTO_SHELLS);
    }
}
