// scripts/lib.sh holds the one list of Debian packages; docker/Dockerfile's
// build stage must install exactly BUILD_PACKAGES less TEST_ONLY_PACKAGES and
// its runtime stage exactly RUNTIME_PACKAGES. A package added to lib.sh (a new
// library) and not to the image, or left in the image after it went, fails
// here, so the image cannot fall behind the build again.
#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tests/test_support.hpp"

namespace roomcast::test {
namespace {

using package_set = std::set<std::string>;

// The words of `text`, '#' comments and backslashes dropped.
void add_words(std::string_view text, package_set& out) {
  std::istringstream in{std::string(text)};
  std::string w;
  while (in >> w) {
    if (w.front() == '#') {
      in.ignore(1 << 20, '\n');
      continue;
    }
    if (w != "\\") out.insert(w);
  }
}

// The words of the bash array NAME=( ... ) in `script`, or none when absent.
package_set bash_array(const std::string& script, const std::string& name) {
  package_set out;
  const auto at = script.find("\n" + name + "=(");
  if (at == std::string::npos) return out;
  const auto open = at + name.size() + 3;
  const auto close = script.find(')', open);
  std::istringstream lines(script.substr(open, close - open));
  for (std::string line; std::getline(lines, line);) add_words(line.substr(0, line.find('#')), out);
  return out;
}

// The packages after `apt-get install ... --no-install-recommends` in stage
// `stage` (1 for the first FROM) of `dockerfile`, up to the next `&&`.
package_set stage_packages(const std::string& dockerfile, int stage) {
  package_set out;
  std::istringstream lines(dockerfile);
  int at = 0;
  bool grabbing = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("FROM ", 0) == 0) ++at;
    if (at != stage) continue;
    constexpr std::string_view flag = "--no-install-recommends";
    if (const auto f = line.find(flag);
        f != std::string::npos && line.find("apt-get install") != std::string::npos) {
      grabbing = true;
      line = line.substr(f + flag.size());
    }
    if (!grabbing) continue;
    if (const auto end = line.find("&&"); end != std::string::npos) {
      line = line.substr(0, end);
      grabbing = false;
    }
    add_words(line, out);
  }
  return out;
}

// What differs between `want` (lib.sh) and `got` (the stage), in words.
std::string differences(const package_set& want, const package_set& got, const std::string& stage) {
  std::string out;
  for (const auto& p : want)
    if (!got.count(p)) out += stage + " lacks " + p + "; ";
  for (const auto& p : got)
    if (!want.count(p)) out += stage + " installs " + p + ", which scripts/lib.sh does not list; ";
  return out;
}

struct lists {
  package_set build, runtime;
};

lists lib_sh_lists() {
  const std::string lib = read_file(source_dir() / "scripts" / "lib.sh");
  lists out;
  out.build = bash_array(lib, "BUILD_PACKAGES");
  for (const auto& p : bash_array(lib, "TEST_ONLY_PACKAGES")) out.build.erase(p);
  out.runtime = bash_array(lib, "RUNTIME_PACKAGES");
  return out;
}

std::string check(const std::string& dockerfile) {
  const lists want = lib_sh_lists();
  return differences(want.build, stage_packages(dockerfile, 1), "the build stage") +
         differences(want.runtime, stage_packages(dockerfile, 2), "the runtime stage");
}

TEST(Packages, LibShHasTheListsTheImageIsCheckedAgainst) {
  const lists l = lib_sh_lists();
  EXPECT_TRUE(l.build.count("libhiredis-dev"));
  EXPECT_FALSE(l.build.count("libgtest-dev")) << "test-only packages are left out of the image";
  EXPECT_TRUE(l.runtime.count("libhiredis0.14"));
  EXPECT_GT(l.build.size(), 10u);
  EXPECT_GT(l.runtime.size(), 10u);
}

TEST(Packages, TheDockerfileInstallsExactlyTheListedPackages) {
  EXPECT_EQ(check(read_file(source_dir() / "docker" / "Dockerfile")), "");
}

TEST(Packages, ADockerfileWithOnePackageRemovedFails) {
  const std::string dockerfile = read_file(source_dir() / "docker" / "Dockerfile");
  for (const std::string removed : {"libbullet-dev ", "libhiredis0.14 "}) {
    std::string less = dockerfile;
    const auto at = less.find(removed);
    ASSERT_NE(at, std::string::npos) << removed;
    less.erase(at, removed.size());
    const std::string found = check(less);
    EXPECT_NE(found.find("lacks " + removed.substr(0, removed.size() - 1)), std::string::npos) << found;
  }
}

}  // namespace
}  // namespace roomcast::test
