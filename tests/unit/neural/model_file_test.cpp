// The actor's model file: round trip and every way a file can be wrong.
#include <torch/serialize/output-archive.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "comap/core/result.hpp"
#include "../../file_contents.hpp"
#include "comap/neural/model_file.hpp"
#include "neural_fixture.hpp"

namespace comap::neural::test {
namespace {

namespace fs = std::filesystem;

class ModelFileTest : public NeuralTest {
 protected:
  void SetUp() override {
    NeuralTest::SetUp();
    dir_ = fs::temp_directory_path() / ("comap_model_file_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// The code and message of what load_actor throws for `file`.
  static Exception load_error(const fs::path& file, ActorConfig config = {}) {
    Actor actor(config);
    try {
      load_actor(actor, file);
    } catch (const Exception& e) {
      return e;
    }
    return Exception(ErrorCode::kInternal, "load_actor did not throw");
  }

  fs::path dir_;
};

bool contains(const Exception& e, const std::string& text) { return std::string(e.what()).find(text) != std::string::npos; }

TEST_F(ModelFileTest, SaveAndLoadGiveIdenticalOutputs) {
  torch::manual_seed(1);
  Actor saved;
  const fs::path file = dir_ / "actor.pt";
  save_actor(saved, file);
  EXPECT_FALSE(fs::exists(dir_ / "actor.pt.tmp"));
  torch::manual_seed(2);  // other initial weights
  Actor loaded;
  const GraphBatch batch = make_batch({random_graph({.robots = 3, .frontiers = 40}, 5)});
  torch::NoGradGuard no_grad;
  ASSERT_FALSE(torch::equal(saved->forward(batch).logits, loaded->forward(batch).logits));
  load_actor(loaded, file);
  EXPECT_TRUE(torch::equal(saved->forward(batch).logits, loaded->forward(batch).logits));
  const ModelFileHeader header = read_model_header(file);
  EXPECT_EQ(header.format, kModelFormat);
  EXPECT_EQ(header.format_version, kModelFormatVersion);
  EXPECT_EQ(header.architecture, ActorConfig{}.architecture());
}

TEST_F(ModelFileTest, AModelFilesBytesLoadAsTheFileDoesAndBadBytesAreNamed) {
  torch::manual_seed(1);
  Actor saved;
  const fs::path file = dir_ / "actor.pt";
  save_actor(saved, file);
  std::vector<std::uint8_t> bytes = comap::testing::read_bytes(file);
  torch::manual_seed(2);
  Actor loaded;
  const GraphBatch batch = make_batch({random_graph({.robots = 3, .frontiers = 40}, 5)});
  torch::NoGradGuard no_grad;
  load_actor(loaded, bytes, "train/policy version 3");
  EXPECT_TRUE(torch::equal(saved->forward(batch).logits, loaded->forward(batch).logits));

  bytes.resize(bytes.size() / 2);
  try {
    load_actor(loaded, bytes, "train/policy version 4");
    FAIL() << "half a model loaded";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kParseError);
    EXPECT_TRUE(contains(e, "train/policy version 4 is not a readable model archive")) << e.what();
  }
  EXPECT_TRUE(torch::equal(saved->forward(batch).logits, loaded->forward(batch).logits));  // unchanged
}

TEST_F(ModelFileTest, AMissingFileIsNamed) {
  const auto e = load_error(dir_ / "nowhere.pt");
  EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  EXPECT_TRUE(contains(e, "nowhere.pt' does not exist")) << e.what();
}

TEST_F(ModelFileTest, ATruncatedFileIsNamed) {
  const fs::path file = dir_ / "actor.pt";
  save_actor(Actor(), file);
  fs::resize_file(file, fs::file_size(file) / 2);
  const auto e = load_error(file);
  EXPECT_EQ(e.code(), ErrorCode::kParseError);
  EXPECT_TRUE(contains(e, file.string() + "' is not a readable model archive")) << e.what();
}

TEST_F(ModelFileTest, AnotherKindOfFileIsNamed) {
  const fs::path text = dir_ / "notes.txt";
  std::ofstream(text) << "not a model\n";
  EXPECT_EQ(load_error(text).code(), ErrorCode::kParseError);
  // A libtorch archive without comap's header.
  const fs::path foreign = dir_ / "foreign.pt";
  torch::serialize::OutputArchive archive;
  archive.write("weight", torch::ones({3}));
  archive.save_to(foreign.string());
  const auto e = load_error(foreign);
  EXPECT_EQ(e.code(), ErrorCode::kParseError);
  EXPECT_TRUE(contains(e, "foreign.pt' has no comap model header")) << e.what();
}

TEST_F(ModelFileTest, AnotherArchitectureIsRefusedNamingBoth) {
  const fs::path file = dir_ / "no_history.pt";
  save_actor(Actor(ActorConfig{.use_history = false}), file);
  const auto e = load_error(file);
  EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(contains(e, "architecture '" + ActorConfig{.use_history = false}.architecture() + "', expected '" +
                              ActorConfig{}.architecture() + "'"))
      << e.what();
  // The same file loads into the architecture it holds.
  Actor matching(ActorConfig{.use_history = false});
  EXPECT_NO_THROW(load_actor(matching, file));
}

TEST_F(ModelFileTest, ReadActorBuildsTheArchitectureTheFileNamesWithItsWeights) {
  for (ActorConfig config : {ActorConfig{}, ActorConfig{.use_history = false},
                             ActorConfig{.affinity = Affinity::kGeodesic}, ActorConfig{.affinity = Affinity::kNodeCorrelation},
                             ActorConfig{.affinity = Affinity::kGeodesicResidual}}) {
    const fs::path file = dir_ / "model.pt";
    torch::manual_seed(3);
    Actor saved(config);
    {
      torch::NoGradGuard no_grad;
      for (auto& p : saved->parameters()) p.add_(0.25);  // weights no fresh actor has
    }
    save_actor(saved, file);
    const Actor read = read_actor(file);
    EXPECT_EQ(read->config().architecture(), config.architecture());
    const auto theirs = read->named_parameters();
    ASSERT_EQ(theirs.size(), saved->named_parameters().size()) << config.architecture();
    for (const auto& p : saved->named_parameters())
      EXPECT_TRUE(torch::equal(theirs[p.key()], p.value())) << config.architecture() << " " << p.key();
    // From bytes (train/policy) too.
    EXPECT_EQ(read_actor(model_bytes(saved), "train/policy version 1")->config().architecture(), config.architecture());
  }
  // An architecture this build does not know is named, with the file.
  const fs::path file = dir_ / "unknown.pt";
  torch::serialize::OutputArchive archive;
  archive.write("comap_format", c10::IValue(std::string(kModelFormat)));
  archive.write("comap_format_version", c10::IValue(kModelFormatVersion));
  archive.write("comap_architecture", c10::IValue(std::string("ans-cen cnn")));
  Actor()->save(archive);
  archive.save_to(file.string());
  try {
    (void)read_actor(file);
    ADD_FAILURE() << "read an unknown architecture";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_TRUE(contains(e, "unknown.pt' holds architecture 'ans-cen cnn', which this build does not know")) << e.what();
  }
}

TEST_F(ModelFileTest, AnotherFormatVersionIsRefused) {
  const fs::path file = dir_ / "future.pt";
  torch::serialize::OutputArchive archive;
  archive.write("comap_format", c10::IValue(std::string(kModelFormat)));
  archive.write("comap_format_version", c10::IValue(kModelFormatVersion + 1));
  archive.write("comap_architecture", c10::IValue(ActorConfig{}.architecture()));
  Actor()->save(archive);
  archive.save_to(file.string());
  const auto e = load_error(file);
  EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(contains(e, "future.pt' has format version 2, expected 1")) << e.what();
}

TEST_F(ModelFileTest, WeightsThatDoNotFitLeaveTheActorUnchanged) {
  // Right header, weights of another shape: a hand-made file.
  const fs::path file = dir_ / "wrong_weights.pt";
  torch::serialize::OutputArchive archive;
  archive.write("comap_format", c10::IValue(std::string(kModelFormat)));
  archive.write("comap_format_version", c10::IValue(kModelFormatVersion));
  archive.write("comap_architecture", c10::IValue(ActorConfig{}.architecture()));
  archive.write("bin_score", torch::ones({2}));
  archive.save_to(file.string());
  torch::manual_seed(3);
  Actor actor;
  const auto before = actor->named_parameters()["node_encoder.0.weight"].clone();
  try {
    load_actor(actor, file);
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kParseError);
    EXPECT_TRUE(contains(e, "wrong_weights.pt': its weights do not fit")) << e.what();
  }
  EXPECT_TRUE(torch::equal(before, actor->named_parameters()["node_encoder.0.weight"]));
}

}  // namespace
}  // namespace comap::neural::test
