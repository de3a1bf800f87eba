// Rigid-body model of the pitch-roll arm, linear in 9 parameters (A-16)/(A-17).
//
// Symbols (all SI):
//   q, dq, ddq   joint angle [rad], velocity [rad/s], acceleration [rad/s^2]
//   a            parameter vector of; a1,a3 [kg m^2] (inertia incl. rotor x gear^2),
//                a8,a9 [N m] (gravity), the rest small inertia/coupling terms
//   H            inertia matrix incl. reflected rotor inertia, H + G^2 I_m of (2-7)
//   Cdq          Coriolis/centrifugal torque C(q,dq) dq [N m]
//   g            gravity torque [N m]
#pragma once

#include "armd/core/types.hpp"

namespace armd {

// The model parameter vector of, as computed by Newton-Euler in the thesis.
Vec9 nominalParameters();

// Inertia matrix H(q) + G^2 I_m of.
Mat22 inertiaMatrix(const Vec9& a, const JointAngles& q);

// C(q, dq) dq of. Only the product is right; see coriolisMatrixChristoffel.
Vec2 coriolisTorque(const Vec9& a, const JointAngles& q, const Vec2& dq);

// Gravity torque g(q) of.
Vec2 gravityTorque(const Vec9& a, const JointAngles& q);

// Christoffel-consistent C(q, dq) built from the inertia parameters a2 and a4, so that
// dH/dt - 2C is skew-symmetric (SPEC 3). Needed by a momentum observer.
Mat22 coriolisMatrixChristoffel(const Vec9& a, const JointAngles& q, const Vec2& dq);

// Regressor for estimation, Y(q, dq, ddq) of: Y a = H ddq + C dq + g.
Mat29 regressorEstimation(const JointAngles& q, const Vec2& dq, const Vec2& ddq);

// Regressor of the control law, Y(q, dq, dq_r, ddq_r) of.
Mat29 regressorControl(const JointAngles& q, const Vec2& dq, const Vec2& dq_r, const Vec2& ddq_r);

}  // namespace armd
