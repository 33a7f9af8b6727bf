// Standard gravity: the one place its value is written.
#pragma once

namespace sail {

// m/s^2. Every world's default (worlds::PhysicsSpec::gravity_m_s2, which the
// physics, the server's robot models and a client's gravity compensation
// take), and what a robot model assumes until it is given its world's.
inline constexpr double kStandardGravity_m_s2 = 9.81;

}  // namespace sail
