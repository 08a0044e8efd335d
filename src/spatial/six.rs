//! What the two spatial vectors share: their 6-vector form (angular part first) and the
//! linear-space operators, written once for [`Force`](super::Force) and
//! [`Motion`](super::Motion).

/// Implements, for a spatial vector type with `angular` and `linear` `Vector3<f64>` fields:
/// `ZERO`, `new`, `from_vector`, `to_vector`, `to_array` (all angular part first), and
/// `+`, `+=`, `-`, unary `-` and `* f64`.
macro_rules! six_vector {
    ($T:ident) => {
        impl $T {
            /// The zero vector.
            pub const ZERO: $T = $T {
                angular: Vector3::new(0.0, 0.0, 0.0),
                linear: Vector3::new(0.0, 0.0, 0.0),
            };

            /// Builds the vector from its angular and linear parts (units as the fields').
            #[inline]
            pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
                Self { angular, linear }
            }

            /// Builds the vector from its six components, angular part first.
            #[inline]
            pub fn from_vector(v: &Vector6<f64>) -> Self {
                Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
            }

            /// The 6-vector `[angular; linear]`.
            #[inline]
            pub fn to_vector(&self) -> Vector6<f64> {
                Vector6::from(self.to_array())
            }

            /// The six components `[angular; linear]` as an array.
            #[inline]
            pub fn to_array(&self) -> [f64; 6] {
                let (a, l) = (&self.angular, &self.linear);
                [a.x, a.y, a.z, l.x, l.y, l.z]
            }
        }

        impl Add for $T {
            type Output = $T;
            #[inline]
            fn add(self, o: $T) -> $T {
                $T::new(self.angular + o.angular, self.linear + o.linear)
            }
        }

        impl AddAssign for $T {
            #[inline]
            fn add_assign(&mut self, o: $T) {
                self.angular += o.angular;
                self.linear += o.linear;
            }
        }

        impl Sub for $T {
            type Output = $T;
            #[inline]
            fn sub(self, o: $T) -> $T {
                $T::new(self.angular - o.angular, self.linear - o.linear)
            }
        }

        impl Neg for $T {
            type Output = $T;
            #[inline]
            fn neg(self) -> $T {
                $T::new(-self.angular, -self.linear)
            }
        }

        impl Mul<f64> for $T {
            type Output = $T;
            #[inline]
            fn mul(self, s: f64) -> $T {
                $T::new(self.angular * s, self.linear * s)
            }
        }
    };
}
