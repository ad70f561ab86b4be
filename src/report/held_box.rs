//! The box as the figures and the animation draw it: the same rectangle the constraint rows hold
//! at the hands (`LiftProblem::geometry` in src/lifting/rows.rs, docs/TASK_FORMAT.md `box.*`).
//!
//! Stopgap until the library exposes the rectangle itself: `lifting` should give one function
//! (e.g. `BoxSpec::rectangle_at(hand) -> (centre, half sizes)`) that both the rows and `report`
//! call. Until then [`HeldBox::rectangle_at`] restates it here, and tests/report.rs
//! (`drawn_box_is_the_constrained_box`) compares it with the rows' own values, so the two
//! cannot drift apart unnoticed.

use crate::lifting::task::BoxSpec;

/// The box held at the hands: a level rectangle `depth_m` front-to-back and `height_m`
/// bottom-to-top, centred forward on the grip point, its bottom `grip_height_m` below it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldBox {
    /// Front-to-back size, m (0: no box drawn).
    pub depth_m: f64,
    /// Bottom-to-top size, m.
    pub height_m: f64,
    /// Height of the grip above the box's bottom, m.
    pub grip_height_m: f64,
}

impl HeldBox {
    /// No box (nothing is drawn).
    pub const NONE: HeldBox = HeldBox {
        depth_m: 0.0,
        height_m: 0.0,
        grip_height_m: 0.0,
    };

    /// The box of a task.
    pub fn of(spec: &BoxSpec) -> HeldBox {
        HeldBox {
            depth_m: spec.depth_m,
            height_m: spec.height_m,
            grip_height_m: spec.grip_height_m,
        }
    }

    /// Whether there is a box to draw (a positive depth).
    pub fn is_drawn(&self) -> bool {
        self.depth_m > 0.0
    }

    /// The rectangle with the grip at `hand` (`[z, y]`, m): its centre `[z, y]` and half sizes
    /// `[depth/2, height/2]`, m, as the rows hold it.
    pub fn rectangle_at(&self, hand: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let half = [0.5 * self.depth_m, 0.5 * self.height_m];
        let centre = [hand[0], hand[1] - self.grip_height_m + half[1]];
        (centre, half)
    }

    /// The four corners with the grip at `hand`, `[z, y]`, m: back bottom, front bottom, front
    /// top, back top.
    pub fn corners_at(&self, hand: [f64; 2]) -> [[f64; 2]; 4] {
        let (c, h) = self.rectangle_at(hand);
        [
            [c[0] - h[0], c[1] - h[1]],
            [c[0] + h[0], c[1] - h[1]],
            [c[0] + h[0], c[1] + h[1]],
            [c[0] - h[0], c[1] + h[1]],
        ]
    }

    /// An input error unless the sizes are finite, within 0–2 m, and the grip within the box.
    pub(crate) fn check(&self, source: &str) -> crate::Result<()> {
        for (field, v) in [
            ("box depth_m", self.depth_m),
            ("box height_m", self.height_m),
        ] {
            if !(v.is_finite() && (0.0..=2.0).contains(&v)) {
                return Err(crate::Error::input(
                    source,
                    field,
                    format!("{v} m is outside 0–2 m"),
                ));
            }
        }
        let g = self.grip_height_m;
        if !(g.is_finite() && (0.0..=self.height_m).contains(&g)) {
            return Err(crate::Error::input(
                source,
                "box grip_height_m",
                format!("{g} m is outside 0–{} m (the box height)", self.height_m),
            ));
        }
        Ok(())
    }
}
