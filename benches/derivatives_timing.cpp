// Times Pinocchio's computeABADerivatives (the forward dynamics' derivatives: ∂a/∂q, ∂a/∂v and
// M⁻¹) and computeRNEADerivatives (the inverse dynamics': ∂τ/∂q, ∂τ/∂v, M) on a robot, at
// fixed random states: the best of seven rounds, ns per call. The model comes from Python's
// pinocchio.buildModelFromUrdf, saved with Model.saveToText. Built and run by
// benches/derivatives_pinocchio.py with the generated C's flags.
#include <chrono>
#include <cstdio>
#include <vector>

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

int main(int argc, char **argv) {
    if (argc < 2) return 2;
    pinocchio::Model model;
    model.loadFromText(argv[1]);
    pinocchio::Data data(model);
    const int states = 64;
    const int reps = argc > 2 ? std::atoi(argv[2]) : 500;
    std::vector<Eigen::VectorXd> q, v, tau;
    std::srand(3);
    for (int s = 0; s < states; ++s) {
        q.push_back(pinocchio::randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq), Eigen::VectorXd::Ones(model.nq)));
        v.push_back(Eigen::VectorXd::Random(model.nv));
        tau.push_back(Eigen::VectorXd::Random(model.nv));
    }
    double sink = 0, best_aba = 1e30, best_rnea = 1e30;
    for (int round = 0; round < 7; ++round) {
        auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) {
            const int s = r % states;
            pinocchio::computeABADerivatives(model, data, q[s], v[s], tau[s]);
            sink += data.ddq_dq(0, 0) + data.ddq_dv(0, 0) + data.Minv(0, 0);
        }
        auto t1 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) {
            const int s = r % states;
            pinocchio::computeRNEADerivatives(model, data, q[s], v[s], tau[s]);
            sink += data.dtau_dq(0, 0) + data.dtau_dv(0, 0);
        }
        auto t2 = std::chrono::steady_clock::now();
        best_aba = std::min(best_aba, std::chrono::duration<double, std::nano>(t1 - t0).count() / reps);
        best_rnea = std::min(best_rnea, std::chrono::duration<double, std::nano>(t2 - t1).count() / reps);
    }
    std::printf("%.1f %.1f %g\n", best_aba, best_rnea, sink);
    return 0;
}
