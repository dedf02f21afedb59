// The method registry and the simulator hook: the core's methods and the registered parts of
// comac_lame and comac_sim (this suite calls comac::register_all(), register_libraries.cpp).
#include <gtest/gtest.h>

#include "comac/data/sim/scene.h"
#include "comac/data/simulator_hook.h"
#include "comac/methods/method_registry.h"
#include "comac/methods/source/source_method.h"
#include "tests/comac/method_fixtures.h"

using namespace comac;
using namespace comac::methods;

namespace {
const models::SourceModel& source() {
  static const models::SourceModel m = test::tiny_source();
  return m;
}

// A method that only reports a name, for registering.
class NamedMethod : public SourceMethod {
 public:
  NamedMethod(const models::SourceModel& s, std::string name) : SourceMethod(s, json::Value()), name_(std::move(name)) {}
  std::string name() const override { return name_; }

 private:
  std::string name_;
};

MethodFactory named(const std::string& name, const std::string& help) {
  return {[name](const models::SourceModel& s, const json::Value&, const std::string&, uint64_t) {
            return std::unique_ptr<Method>(std::make_unique<NamedMethod>(s, name));
          },
          [help] { return help; }};
}
}  // namespace

TEST(MethodRegistry, KeepsTheTableOrderWithLameRegisteredFromItsLibrary) {
  // The order `comac table --methods all` runs them in, and the rows of Table 1.
  const std::vector<std::string> expected = {"source", "pslabel", "tent", "lame", "xmuda_pl", "mmtta",
                                             "mmtta_rs", "cotta", "eata", "eta", "comac"};
  std::vector<std::string> names = method_names();
  names.resize(std::min(names.size(), expected.size()));  // other tests may append their own
  EXPECT_EQ(names, expected);
  EXPECT_EQ(make_method("lame", source(), json::Value(), 1)->name(), "lame");
  EXPECT_NE(method_settings_help("lame").find("affinity"), std::string::npos);
}

TEST(MethodRegistry, AppendsANewNameAndReplacesAnExistingOne) {
  register_method("registry-test", named("first", "help one"));
  std::vector<std::string> names = method_names();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.back(), "registry-test");
  EXPECT_EQ(make_method("registry-test", source(), json::Value(), 1)->name(), "first");
  register_method("registry-test", named("second", "help two"));
  EXPECT_EQ(method_names(), names) << "replacing keeps the name's place";
  EXPECT_EQ(make_method("registry-test", source(), json::Value(), 1)->name(), "second");
  EXPECT_EQ(method_settings_help("registry-test"), "help two");
  EXPECT_THROW(register_method("incomplete", MethodFactory{}), Error);
}

TEST(MethodRegistry, AnUnknownNameListsTheMethods) {
  try {
    make_method("bogus", source(), json::Value(), 1);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'bogus'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tent"), std::string::npos) << e.what();
  }
  EXPECT_THROW(method_settings_help("bogus"), Error);
}

TEST(SimulatorHook, ReportsTheRegisteredSimulatorsIsa) {
  EXPECT_EQ(data::simulator_embree_isa(), data::sim::embree_isa());
  EXPECT_THROW(data::set_simulator({}), Error);
}
