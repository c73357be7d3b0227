//! GJK on the support maps (a capsule as its segment, which converges far faster), and
//! parry's query dispatcher for what is not one.

use rapier3d::geometry::Collider;
use rapier3d::math::Pose;
use rapier3d::parry::query::contact::contact_support_map_support_map_with_params;
use rapier3d::parry::query::gjk::{GJKResult, VoronoiSimplex};
use rapier3d::parry::query::{QueryDispatcher, Unsupported};
use rapier3d::parry::shape::SupportMap;

use super::closed::Rounded;
use super::{Core, Separation};

/// Parry's GJK on the pair's cores, with the cuboids and segments by type rather than
/// behind `dyn`, so that their support functions inline; `Intersection` (the dispatcher)
/// for shapes that are not support maps, or for a ball with anything but a ball, a capsule
/// or a cuboid (parry's point projection is exact there, and cheaper).
pub(super) fn gjk(pos12: &Pose, core1: Core, core2: Core, max_distance: f32) -> GJKResult {
    fn with<G1: SupportMap + ?Sized>(pos12: &Pose, g1: &G1, core2: Core, max: f32) -> GJKResult {
        match core2 {
            Core::Cuboid(g2) => run(pos12, g1, g2, max),
            Core::Rounded(Rounded::Capsule { segment, .. }) => run(pos12, g1, &segment, max),
            Core::Support(g2) => run(pos12, g1, g2, max),
            Core::Rounded(Rounded::Ball(_)) | Core::Other => GJKResult::Intersection,
        }
    }
    fn run<G1, G2>(pos12: &Pose, g1: &G1, g2: &G2, max: f32) -> GJKResult
    where
        G1: SupportMap + ?Sized,
        G2: SupportMap + ?Sized,
    {
        let simplex = &mut VoronoiSimplex::new();
        contact_support_map_support_map_with_params(pos12, g1, g2, max, simplex, None)
    }
    match core1 {
        Core::Cuboid(g1) => with(pos12, g1, core2, max_distance),
        Core::Rounded(Rounded::Capsule { segment, .. }) => {
            with(pos12, &segment, core2, max_distance)
        }
        Core::Support(g1) => with(pos12, g1, core2, max_distance),
        Core::Rounded(Rounded::Ball(_)) | Core::Other => GJKResult::Intersection,
    }
}

/// The separation by parry's query dispatcher: what no faster path measures.
pub(super) fn by_dispatcher(
    dispatcher: &dyn QueryDispatcher,
    first: &Collider,
    second: &Collider,
    max_distance: f32,
) -> Result<Option<Separation>, Unsupported> {
    let (pos1, pos2) = (first.position(), second.position());
    let pos12 = pos1.inv_mul(pos2);
    let contact = dispatcher.contact(&pos12, first.shape(), second.shape(), max_distance)?;
    // parry gives each point in its own shape's frame, and normal1 in the first's frame.
    Ok(contact.map(|c| Separation {
        distance: c.dist,
        normal: -(pos1.rotation * c.normal1),
        witness1: pos1 * c.point1,
        witness2: pos2 * c.point2,
    }))
}
