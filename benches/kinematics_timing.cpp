// Times Pinocchio's task-space kinematics on a robot, at fixed random states, the best of seven
// rounds, ns per call: one frame's placement with its LOCAL_WORLD_ALIGNED Jacobian
// (computeFrameJacobian, which places the frame's joints on the way), the centre of mass with
// its Jacobian (jacobianCenterOfMass, which computes both) and the centroidal map
// (computeCentroidalMap). Usage: timing MODEL.txt FRAME_NAME. Built and run by
// benches/urdf_pinocchio.py --time-kinematics with the generated C's flags.
#include <chrono>
#include <cstdio>
#include <vector>

#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

int main(int argc, char **argv) {
    if (argc < 3) return 2;
    pinocchio::Model model;
    model.loadFromText(argv[1]);
    pinocchio::Data data(model);
    const auto fid = model.getFrameId(argv[2], pinocchio::BODY);
    if (fid >= model.frames.size()) return 3;
    const int states = 64, reps = 2000;
    std::vector<Eigen::VectorXd> q;
    std::srand(3);
    for (int s = 0; s < states; ++s)
        q.push_back(pinocchio::randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq), Eigen::VectorXd::Ones(model.nq)));
    pinocchio::Data::Matrix6x J(6, model.nv);
    double sink = 0, best[3] = {1e30, 1e30, 1e30};
    for (int round = 0; round < 7; ++round) {
        auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) {
            J.setZero();
            pinocchio::computeFrameJacobian(model, data, q[r % states], fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
            sink += J(0, 0) + data.oMf[fid].translation()[0];
        }
        auto t1 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) {
            sink += pinocchio::jacobianCenterOfMass(model, data, q[r % states])(0, 0) + data.com[0][0];
        }
        auto t2 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) {
            sink += pinocchio::computeCentroidalMap(model, data, q[r % states])(0, 0);
        }
        auto t3 = std::chrono::steady_clock::now();
        auto ns = [&](auto a, auto b) { return std::chrono::duration<double, std::nano>(b - a).count() / reps; };
        best[0] = std::min(best[0], ns(t0, t1));
        best[1] = std::min(best[1], ns(t1, t2));
        best[2] = std::min(best[2], ns(t2, t3));
    }
    std::printf("%.1f %.1f %.1f %g\n", best[0], best[1], best[2], sink);
    return 0;
}
