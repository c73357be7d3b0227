//! How far apart a pair may be and still matter.

use hyperguide_field::Safety;

/// How far apart a pair may be and still matter: the barrier's `d0` always; beyond it,
/// for the deflection, out to its range, for pairs fast enough to close within its
/// horizon; and for the safety filter, as far as the pair needs to stop.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ranges {
    pub d0: f32,
    /// The deflection's range (0 when it is off), m.
    pub deflection: f32,
    /// The deflection's time horizon, s.
    pub horizon: f32,
    pub safety: Safety,
    pub dt: f32,
}

impl Ranges {
    /// The farthest the barrier or the deflection can matter, m.
    pub fn widest(&self) -> f32 {
        self.d0.max(self.deflection)
    }

    /// How far apart a pair at this relative speed, with this braking, may be listed, m.
    /// Both ranges grow with the speed, taken at twice its value, so that a list built
    /// now still holds the pairs that matter while the speeds change.
    pub fn watch_distance(&self, relative_speed: f32, braking: f32) -> f32 {
        let fast = 2.0 * relative_speed;
        self.d0
            .max((self.horizon * fast).min(self.deflection))
            .max(self.safety.watch_distance(fast, braking, self.dt))
    }
}
