// ACT's modules (policy/src/act_model.h): the loss's KL and L1 terms on known
// inputs, a tiny ACT whose loss falls on a toy task, bit-identical
// predictions for the same weights and inputs, and refused shapes.
#include "act_model.h"

#include <gtest/gtest.h>

#include <torch/torch.h>

#include "sail/common/check.h"

namespace sail::policy::detail {
namespace {

ActConfig Tiny() {
  ActConfig c;
  c.chunk = 4;
  c.hidden_dim = 32;
  c.heads = 4;
  c.encoder_layers = 1;
  c.decoder_layers = 1;
  c.feedforward_dim = 64;
  c.latent_dim = 8;
  c.dropout = 0.0;
  return c;
}

TEST(ActLoss, KlAndL1TermsOnKnownInputs) {
  // KL(N(0, 1) || N(0, 1)) = 0; with mu = 1 each dimension adds 1/2; with
  // logvar = log 2 each adds (2 - 1 - log 2) / 2.
  const torch::Tensor zero = torch::zeros({3, 8});
  EXPECT_NEAR(GaussianKl(zero, zero).item<double>(), 0.0, 1e-9);
  EXPECT_NEAR(GaussianKl(torch::ones({3, 8}), zero).item<double>(), 4.0, 1e-6);
  EXPECT_NEAR(GaussianKl(zero, torch::full({3, 8}, std::log(2.0))).item<double>(),
              8 * (2.0 - 1.0 - std::log(2.0)) / 2, 1e-6);
  // L1 over the steps that exist: the padded step's error of 100 is ignored.
  ActConfig c = Tiny();
  c.kl_weight = 10;
  ActOutput out;
  out.actions = torch::zeros({1, 4, 2});
  out.critical = torch::zeros({1, 4});
  out.mu = torch::ones({1, 8});
  out.logvar = torch::zeros({1, 8});
  torch::Tensor target = torch::ones({1, 4, 2});
  target[0][3] = 100.0;
  const torch::Tensor pad = torch::tensor({{false, false, false, true}});
  const ActLoss l = ComputeActLoss(out, target, pad, {}, c);
  EXPECT_NEAR(l.l1.item<double>(), 1.0, 1e-6);
  EXPECT_NEAR(l.kl.item<double>(), 4.0, 1e-6);
  EXPECT_NEAR(l.total.item<double>(), 1.0 + 10 * 4.0, 1e-5);
  // The critical term: logits 0 give log 2 per valid step.
  const ActLoss with_labels = ComputeActLoss(out, target, pad, torch::ones({1, 4}), c);
  EXPECT_NEAR(with_labels.critical.item<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(with_labels.total.item<double>(), 41.0 + 0.1 * std::log(2.0), 1e-5);
}

TEST(ActModel, ATinyActLearnsAToyChunkAndPredictsBitIdentically) {
  torch::manual_seed(0);
  const ActConfig c = Tiny();
  ActModel model(c, 2, 3);
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(1e-3));
  at::Generator gen = at::detail::createCPUGenerator(7);
  // The chunk a_k = (k + 1) / K * [x0, x1, x0 - x1]: a function of the observation.
  const auto batch = [&](int64_t b) {
    const torch::Tensor x = torch::rand({b, 2}, gen) * 2 - 1;
    const torch::Tensor steps = torch::arange(1, c.chunk + 1).to(torch::kFloat) / c.chunk;
    const torch::Tensor a =
        torch::stack({x.select(1, 0), x.select(1, 1), x.select(1, 0) - x.select(1, 1)}, 1);
    return std::make_pair(x, steps.view({1, c.chunk, 1}) * a.unsqueeze(1));
  };
  const auto [val_x, val_a] = batch(64);
  const torch::Tensor no_pad = torch::zeros({64, c.chunk}, torch::kBool);
  const auto val_l1 = [&] {
    torch::NoGradGuard g;
    model->eval();
    const double l1 = (model->forward(val_x).actions - val_a).abs().mean().item<double>();
    model->train();
    return l1;
  };
  const double before = val_l1();
  for (int step = 0; step < 300; ++step) {
    const auto [x, a] = batch(32);
    const ActOutput out = model->forward(x, a, torch::zeros({32, c.chunk}, torch::kBool), &gen);
    const ActLoss l = ComputeActLoss(out, a, torch::zeros({32, c.chunk}, torch::kBool), {}, c);
    opt.zero_grad();
    l.total.backward();
    opt.step();
  }
  const double after = val_l1();
  EXPECT_LT(after, 0.3 * before) << "L1 at z = 0 went from " << before << " to " << after;
  // Inference (z = 0) is a pure function of weights and input.
  torch::NoGradGuard g;
  model->eval();
  const torch::Tensor p1 = model->forward(val_x).actions;
  const torch::Tensor p2 = model->forward(val_x).actions;
  EXPECT_TRUE(torch::equal(p1, p2));
  EXPECT_FALSE(model->forward(val_x).mu.defined());
}

TEST(ActModel, RefusesBadShapesAndConfigurations) {
  ActModel model(Tiny(), 2, 3);
  EXPECT_THROW(model->forward(torch::zeros({1, 5})), Error);
  EXPECT_THROW(model->forward(torch::zeros({1, 2}), torch::zeros({1, 3, 3}),
                              torch::zeros({1, 3}, torch::kBool)),
               Error);
  ActConfig bad = Tiny();
  bad.hidden_dim = 30;  // not a multiple of 4 heads
  EXPECT_THROW(CheckActConfig(bad), Error);
  bad = Tiny();
  bad.dropout = 1.0;
  EXPECT_THROW(CheckActConfig(bad), Error);
}

}  // namespace
}  // namespace sail::policy::detail
