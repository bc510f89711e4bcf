#pragma once
// The trajectory-following controller of the engine, behind one interface, so
// that the thesis' own design runs through the very same service path as ours
// (`mecanum sim --controller thesis`) and every figure can be compared.
//
//   CascadeController  ours: feed-forward taken `lead` ahead (the wheels' lag),
//                      P on the pose plus an integral on the position while the
//                      reference moves (slip), summed in the world frame and
//                      rotated once into the vehicle frame, every tick.
//   ThesisController   the thesis' (DIGEST 5-6): P on the pose, kp 1.2 1/s and
//                      kphi 0.7 1/s, recomputed every 0.1 s and held between,
//                      the translation capped at 255 mm/s, and its frame
//                      error: the world-frame feed-forward added to the
//                      vehicle-frame correction without rotating it.
// Pure: time is an argument.

#include <memory>
#include <string>

#include "control/pose_controller.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum {

struct ControlInput {
  double t = 0;
  TrajectoryState reference;  ///< at t
  Twist2 feedforward;         ///< world-frame reference velocity at t + lead()
  Pose2 estimate;
};

class TrackingController {
 public:
  virtual ~TrackingController() = default;
  /// How far ahead the engine should take the feed-forward (s).
  [[nodiscard]] virtual double lead() const = 0;
  /// The vehicle-frame command for this tick.
  virtual Twist2 command(const ControlInput& in, const MecanumConfig& kinematics) = 0;
  /// Forget internal state (integral, held command): after a stop, a fault, docking.
  virtual void reset() = 0;
  /// Whether the mission ends by docking (control/docking.hpp) or, as the thesis', by holding.
  [[nodiscard]] virtual bool docks() const = 0;
};

struct CascadeGains {
  PoseControllerGains pose{5.0, 3.0};  ///< the engine's defaults (service/engine.hpp)
  double lead = 0.10;                  ///< s
  double ki = 5.0;                     ///< 1/s^2
  double integral_limit = 20.0;        ///< mm*s
  /// s: the wheels act on a command this late (radio + motor lag); while the vehicle
  /// turns, the translation is rotated into the frame it will have by then.
  double turn_lag = 0.06;
};

class CascadeController final : public TrackingController {
 public:
  explicit CascadeController(const CascadeGains& g) : g_(g) {}
  [[nodiscard]] double lead() const override { return g_.lead; }
  Twist2 command(const ControlInput& in, const MecanumConfig& kinematics) override;
  void reset() override { integral_ = {}; }
  [[nodiscard]] bool docks() const override { return true; }

 private:
  CascadeGains g_;
  Vec2 integral_{};
  double last_t_ = 0;
};

struct ThesisGains {
  double kp = 1.2;           ///< 1/s (DIGEST 5)
  double kphi = 0.7;         ///< 1/s (0.7..1.0 documented; the lower end)
  double period = 0.1;       ///< s, its sampling of the trajectory and its loop
  double max_speed = 255.0;  ///< mm/s, translation cap (rotation never capped)
};

class ThesisController final : public TrackingController {
 public:
  explicit ThesisController(const ThesisGains& g) : g_(g) {}
  [[nodiscard]] double lead() const override { return 0.0; }
  Twist2 command(const ControlInput& in, const MecanumConfig& kinematics) override;
  void reset() override { next_t_ = -1e300, held_ = {}; }
  [[nodiscard]] bool docks() const override { return false; }

 private:
  ThesisGains g_;
  double next_t_ = -1e300;
  Twist2 held_{};
};

/// "ours" or "thesis" -> a controller (nullptr for an unknown name).
std::unique_ptr<TrackingController> make_controller(const std::string& name,
                                                    const CascadeGains& ours,
                                                    const ThesisGains& thesis);

}  // namespace mecanum
