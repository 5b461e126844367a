// A multi-layer perceptron loaded from a proto::Policy: input normalisation,
// dense layers with activations. forward() does no heap allocation: every
// buffer is sized when the network is loaded.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "proto/policy.pb.h"

namespace pitwall {

class Mlp {
 public:
  // Throws std::invalid_argument naming the layer whose shapes do not fit.
  static Mlp from_proto(const proto::Policy& policy);
  static Mlp load(const std::string& path);  // binary protobuf file

  int inputs() const { return inputs_; }
  int outputs() const { return layers_.empty() ? inputs_ : static_cast<int>(layers_.back().b.size()); }

  // The network's output for one input; valid until the next call.
  const Eigen::VectorXf& forward(const Eigen::Ref<const Eigen::VectorXf>& x);

 private:
  struct Layer {
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w;
    Eigen::VectorXf b;
    proto::DenseLayer::Activation activation;
    Eigen::VectorXf out;
  };
  int inputs_ = 0;
  Eigen::VectorXf mean_, inv_std_, normalized_;
  float clip_ = 0;
  std::vector<Layer> layers_;
};

}  // namespace pitwall
