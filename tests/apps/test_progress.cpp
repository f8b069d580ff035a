// The progress bar draws only when enabled (a terminal) and ends its line.
#include <gtest/gtest.h>

#include <sstream>

#include "progress.hpp"

namespace fixlag::cli {
namespace {

TEST(Progress, DisabledWritesNothing) {
  std::ostringstream out;
  {
    ProgressBar bar(out, false, "run", 10);
    for (std::size_t i = 0; i <= 10; ++i) bar.update(i);
    bar.finish();
  }
  EXPECT_TRUE(out.str().empty());
}

TEST(Progress, RenderAndFinish) {
  std::ostringstream out;
  ProgressBar bar(out, true, "run", 10, std::chrono::milliseconds(0));
  EXPECT_EQ(bar.render(5), "run [###############...............]  50% 5/10");
  EXPECT_EQ(bar.render(10), "run [##############################] 100% 10/10");
  bar.update(5);
  bar.finish();
  EXPECT_EQ(out.str(), "\rrun [###############...............]  50% 5/10"
                       "\rrun [##############################] 100% 10/10\n");
}

}  // namespace
}  // namespace fixlag::cli
