#pragma once

// The third-party URDFs of the model tests are not ours to ship: they live in <shared>/models,
// beside the repository or where RWBC_SHARED_DIR points (the environment at run time, else the
// CMake cache value). Tests that need them skip, with kMissingSharedModels as the reason, when
// that folder is absent.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace rwbc::test {

/// The skip reason, the same text for every such test, so the run's summary groups them.
inline constexpr const char* kMissingSharedModels =
    "third-party URDFs absent: no models/SOURCES.md in RWBC_SHARED_DIR (set it to the folder that "
    "holds models/)";

/// \return the folder of the third-party URDFs: $RWBC_SHARED_DIR/models if that variable is set
/// and not empty, else the build's RWBC_SHARED_DIR/models.
inline std::string SharedModelsDir() {
  const char* env = std::getenv("RWBC_SHARED_DIR");
  return std::string(env != nullptr && *env != '\0' ? env : RWBC_SHARED_DIR) + "/models";
}

/// \return true if SharedModelsDir() holds the models (its SOURCES.md names each file's origin).
inline bool HaveSharedModels() {
  return std::filesystem::exists(SharedModelsDir() + "/SOURCES.md");
}

/// \return the path of third-party URDF \p file.
inline std::string SharedModel(const std::string& file) { return SharedModelsDir() + "/" + file; }

}  // namespace rwbc::test

/// Skips the current test (GTEST_SKIP) when the third-party URDFs are absent.
#define RWBC_SKIP_WITHOUT_SHARED_MODELS()                              \
  if (!::rwbc::test::HaveSharedModels())                               \
  GTEST_SKIP() << ::rwbc::test::kMissingSharedModels << "; looked in " \
               << ::rwbc::test::SharedModelsDir()
