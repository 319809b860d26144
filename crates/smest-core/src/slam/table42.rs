//! Table 4.2 literally (SPEC 5.2, [`super::SlamMethod::Table42`]): the steps 2-3 built only
//! from the sums and two-strip intersections of the set class, no exact-support strips.
//!
//! 2. `P_CRi = P{P_li + P{M_R^i}}` (Proposition 4.3 rectangle `P{M_L^i}`, reflected exactly,
//!    then Theorem 3.1); `P_CR = P{P_CR ∩ P_CRi}`; `P_p(k|k) = P{P_p(k|k-1) ∩ P_CR}`.
//! 3. `P_Cli = P{P_p(k|k) + P{M_L^i}}`; `P_li(k|k) = P{P_li(k|k-1) ∩ P_Cli}` (at a first
//!    sighting `P_Cli` itself, SPEC 5.3).
//!
//! Every operation returns a set containing its exact result, so each set contains the truth
//! whenever the table's hypotheses hold.

use super::set::SlamSet;
use crate::Result;

/// `P_CRi = P{P_li + P{M_R^i}}` with `P{M_R^i} = -P{M_L^i}` ((4.20); the rectangle of
/// Proposition 4.3 reflected exactly), the sum by Theorem 3.1.
pub(super) fn robot_constraint<S: SlamSet>(landmark: &S, offset: &S::Offset) -> Result<S> {
    landmark.sum(&S::offset_set(offset).reflected())
}

/// `P_Cli = P{P_p(k|k) + P{M_L^i}}` (Proposition 4.3, then Theorem 3.1).
pub(super) fn landmark_constraint<S: SlamSet>(robot: &S, offset: &S::Offset) -> Result<S> {
    robot.sum(&S::offset_set(offset))
}

/// `P{a ∩ b}`: `a` cut by the two strips of `b` (Theorem 2.6). [`crate::Error::Empty`] when
/// the intersection is empty.
pub(super) fn intersect<S: SlamSet>(a: &S, b: &S) -> Result<S> {
    let mut out = a.clone();
    out.intersect_in_place(b)?;
    Ok(out)
}

/// Step 3 for one measurement: `P{prev ∩ P_Cli}`, or `P_Cli` when the landmark was unbounded.
pub(super) fn landmark_update<S: SlamSet>(
    prev: Option<&S>,
    robot: &S,
    offset: &S::Offset,
) -> Result<S> {
    let c = landmark_constraint(robot, offset)?;
    match prev {
        None => Ok(c),
        Some(l) => intersect(l, &c),
    }
}
