// Pinocchio's own aba and rnea evaluated on casadi::SX (pinocchio/autodiff/casadi.hpp) and
// printed as C by casadi::CodeGenerator: the "Pinocchio-CasADi" peer of benches/peers.py.
//
//   pinocchio_casadi MODEL.txt OUT_DIR   MODEL.txt: the robot's pinocchio.Model.saveToText;
//                                        writes OUT_DIR/peer_pc.c (pc_aba, pc_rnea) and prints
//                                        each function's operation count
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <casadi/casadi.hpp>
#include <iostream>

static long operations(const casadi::Function &f) {
  long n = 0;
  for (casadi_int k = 0; k < f.n_instructions(); ++k) {
    casadi_int op = f.instruction_id(k);
    if (op != casadi::OP_INPUT && op != casadi::OP_OUTPUT && op != casadi::OP_CONST &&
        op != casadi::OP_PARAMETER)
      ++n;
  }
  return n;
}

int main(int argc, char **argv) {
  if (argc != 3) {
    std::cerr << "usage: pinocchio_casadi MODEL.txt OUT_DIR\n";
    return 2;
  }
  typedef casadi::SX AD;
  typedef pinocchio::ModelTpl<AD> ADModel;
  typedef ADModel::Data ADData;
  typedef Eigen::Matrix<AD, Eigen::Dynamic, 1> Vec;
  pinocchio::Model model;
  model.loadFromText(argv[1]);
  ADModel ad = model.cast<AD>();
  ADData data(ad);
  casadi::SX q = casadi::SX::sym("q", model.nq), v = casadi::SX::sym("v", model.nv),
             tau = casadi::SX::sym("tau", model.nv), a = casadi::SX::sym("a", model.nv);
  Vec qa(model.nq), va(model.nv), ta(model.nv), aa(model.nv);
  pinocchio::casadi::copy(q, qa);
  pinocchio::casadi::copy(v, va);
  pinocchio::casadi::copy(tau, ta);
  pinocchio::casadi::copy(a, aa);
  pinocchio::aba(ad, data, qa, va, ta);
  casadi::SX ddq(model.nv, 1);
  pinocchio::casadi::copy(data.ddq, ddq);
  pinocchio::rnea(ad, data, qa, va, aa);
  casadi::SX t(model.nv, 1);
  pinocchio::casadi::copy(data.tau, t);
  casadi::Function aba("pc_aba", {q, v, tau}, {ddq});
  casadi::Function rnea("pc_rnea", {q, v, a}, {t});
  casadi::CodeGenerator cg("peer_pc.c");
  cg.add(aba);
  cg.add(rnea);
  cg.generate(std::string(argv[2]) + "/");
  std::cout << "nq " << model.nq << " nv " << model.nv << " aba " << operations(aba) << " rnea "
            << operations(rnea) << "\n";
  return 0;
}
