//! A model's struct made a lane value from one list of its fields:
//! [`lane_fields!`](crate::lane_fields) derives [`Gather`](super::Gather),
//! [`LaneSplice`](super::LaneSplice) and [`Keep`](super::Keep) for a struct generic over
//! `F: Real`, so that building a batch from one-lane values, refilling a lane and keeping the
//! old state outside a mask are written once, not field by field in each model;
//! [`lane_splice!`](crate::lane_splice) derives [`LaneSplice`](super::LaneSplice) alone (a
//! struct that is not gathered, such as one borrowing its configuration).

/// [`Gather`](crate::core::Gather), [`LaneSplice`](crate::core::LaneSplice) and
/// [`Keep`](crate::core::Keep) for a struct `S<F: Real>` from its fields: `lanes` are per lane
/// and fixed during a run (parameters), `state` per lane and kept by [`Keep`](crate::core::Keep)
/// (the discrete state an update changes), `shared` equal in every lane of a lockstep (taken
/// from lane 0 by `gather`, left alone by `splice`). Each listed field is itself a lane value
/// (`F`, `F::Mask`, an array of them or a struct with these derives).
///
/// ```ignore
/// lane_fields!(ReferenceFilter { lanes: [omega], state: [y, v, a] });
/// lane_fields!(RopeAngleController {
///     lanes: [gains, delta_f_rmax, epsilon, radius, c_m3],
///     shared: [switching],
/// });
/// ```
#[macro_export]
macro_rules! lane_fields {
    ($ty:ident {
        $(lanes: [$($lane:ident),* $(,)?] $(,)?)?
        $(state: [$($state:ident),* $(,)?] $(,)?)?
        $(shared: [$($shared:ident),* $(,)?] $(,)?)?
    }) => {
        impl<F: $crate::core::Real> $crate::core::Gather for $ty<F> {
            type One = $ty<f64>;
            fn gather(lane: impl Fn(usize) -> $ty<f64>) -> Self {
                $ty {
                    $($( $lane: $crate::core::Gather::gather(|i| lane(i).$lane), )*)?
                    $($( $state: $crate::core::Gather::gather(|i| lane(i).$state), )*)?
                    $($( $shared: lane(0).$shared, )*)?
                }
            }
        }
        impl<F: $crate::core::Real> $crate::core::Keep<F::Mask> for $ty<F> {
            #[inline(always)]
            #[allow(unused_variables)]
            fn keep(&mut self, m: F::Mask, old: &Self) {
                $($( $crate::core::Keep::keep(&mut self.$state, m, &old.$state); )*)?
            }
        }
        $crate::lane_splice!($ty { $($($lane,)*)? $($($state,)*)? });
    };
}

/// [`LaneSplice`](crate::core::LaneSplice) for a struct generic over `F: Real`, field by field:
/// the listed fields are per lane (each a [`LaneSplice`](crate::core::LaneSplice)), the others
/// shared by the lockstep.
///
/// ```ignore
/// lane_splice!(Torques { cylinder, winch, gantry });
/// ```
#[macro_export]
macro_rules! lane_splice {
    ($ty:ident<$lt:lifetime> { $($field:ident),* $(,)? }) => {
        impl<F: $crate::core::Real> $crate::core::LaneSplice for $ty<$lt, F> {
            #[inline(always)]
            fn splice(&mut self, l: usize, from: &Self) {
                $( $crate::core::LaneSplice::splice(&mut self.$field, l, &from.$field); )*
            }
        }
    };
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl<F: $crate::core::Real> $crate::core::LaneSplice for $ty<F> {
            #[inline(always)]
            fn splice(&mut self, l: usize, from: &Self) {
                $( $crate::core::LaneSplice::splice(&mut self.$field, l, &from.$field); )*
            }
        }
    };
}
