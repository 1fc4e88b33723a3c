// Child programs without a shell and output file stems (issue 30, item 1).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "mcpc/sim/child_process.hpp"

namespace {

using mcpc::sim::CommandPipe;
using mcpc::sim::is_safe_file_stem;
using mcpc::sim::output_file_stem;
using mcpc::sim::run_command;

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

std::string scratch(const char* leaf) {
  return std::string(::testing::TempDir()) + "mcpc_child_" + std::to_string(::getpid()) + "_" +
         leaf;
}

TEST(ChildProcess, ArgumentsReachTheChildVerbatim) {
  const std::string sentinel = scratch("injected");
  std::remove(sentinel.c_str());
  // Each hostile string is one argument: test(1) compares it with itself. Through a shell each of
  // them would run `touch`.
  for (const std::string& hostile :
       {"q'; touch " + sentinel + "; echo '", "$(touch " + sentinel + ")",
        "`touch " + sentinel + "`", "a\"; touch " + sentinel + "; \"", "x && touch " + sentinel}) {
    EXPECT_EQ(run_command({"test", hostile, "=", hostile}), 0) << hostile;
    EXPECT_EQ(run_command({"test", hostile, "=", "other"}), 1) << hostile;
  }
  EXPECT_FALSE(exists(sentinel));
}

TEST(ChildProcess, StatusOfMissingProgramsAndSignals) {
  EXPECT_EQ(run_command({}), -1);
  EXPECT_EQ(run_command({"mcpc-no-such-program-anywhere"}), -1);
  EXPECT_EQ(run_command({"false"}), 1);
  EXPECT_EQ(run_command({"sh", "-c", "exit 7"}), 7);
  EXPECT_EQ(run_command({"sh", "-c", "kill -TERM $$"}), 128 + 15);
}

TEST(ChildProcess, PipeFeedsTheChildsStdin) {
  const std::string out = scratch("pipe_out");
  {
    CommandPipe pipe({"dd", "of=" + out, "status=none"});
    ASSERT_TRUE(pipe.is_open());
    EXPECT_TRUE(pipe.write("one line\n", 9));
    EXPECT_EQ(pipe.close(), 0);
    EXPECT_FALSE(pipe.is_open());
    EXPECT_FALSE(pipe.write("x", 1));
    EXPECT_EQ(pipe.close(), 0);  // idempotent
  }
  std::FILE* f = std::fopen(out.c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[32] = {};
  ASSERT_NE(std::fgets(buf, sizeof(buf), f), nullptr);
  std::fclose(f);
  std::remove(out.c_str());
  EXPECT_STREQ(buf, "one line\n");
  EXPECT_THROW(CommandPipe({"mcpc-no-such-program-anywhere"}), std::runtime_error);
  EXPECT_THROW(CommandPipe(std::vector<std::string>{}), std::invalid_argument);
}

TEST(ChildProcess, PipeToAChildThatExitsEarlyDoesNotKillUs) {
  CommandPipe pipe({"true"});
  ::usleep(50000);
  const std::string block(1 << 17, 'x');  // more than a pipe buffer
  EXPECT_FALSE(pipe.write(block.data(), block.size()));
  EXPECT_EQ(pipe.close(), 0);
}

TEST(OutputFileStem, StaysInsideTheFolder) {
  EXPECT_EQ(output_file_stem("examples/motions/walk_flat.yaml"), "walk_flat");
  EXPECT_EQ(output_file_stem("/a/b/ladder.v2.yaml"), "ladder.v2");
  EXPECT_EQ(output_file_stem("noext"), "noext");
  EXPECT_EQ(output_file_stem(".hidden.yaml"), "_hidden");
  EXPECT_EQ(output_file_stem("..yaml"), "_");
  EXPECT_EQ(output_file_stem("dir/"), "dir");
  EXPECT_EQ(output_file_stem(""), "motion");
  EXPECT_EQ(output_file_stem("/"), "motion");
  EXPECT_EQ(output_file_stem("q';touch X;'.yaml"), "q__touch_X__");
  EXPECT_EQ(output_file_stem("--out.yaml"), "--out");
  EXPECT_EQ(output_file_stem(std::string(300, 'a') + ".yaml").size(), 128u);
  for (const char* p : {"a/../../b.yaml", "../..", "x y\t\n.yaml", "\xff\xfe.yaml", "..."}) {
    EXPECT_TRUE(is_safe_file_stem(output_file_stem(p))) << p << " -> " << output_file_stem(p);
  }
  EXPECT_FALSE(is_safe_file_stem(""));
  EXPECT_FALSE(is_safe_file_stem(".."));
  EXPECT_FALSE(is_safe_file_stem("a/b"));
  EXPECT_FALSE(is_safe_file_stem(".x"));
  EXPECT_FALSE(is_safe_file_stem(std::string(129, 'a')));
  EXPECT_TRUE(is_safe_file_stem("walk_flat-2.v1"));
}

}  // namespace
