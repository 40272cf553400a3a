// The transport's cached getpid (protocol/transport/transport.cpp): the same answer as the
// system call, in the parent and in a forked child, and the one libzmq's calls resolve to.
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dlfcn.h>

#include "transport/transport.hpp"

namespace {
pid_t kernel_pid() { return pid_t(::syscall(SYS_getpid)); }
}  // namespace

TEST(PidCache, MatchesTheSystemCall) { EXPECT_EQ(::getpid(), kernel_pid()); }

TEST(PidCache, AForkedChildSeesItsOwnPid) {
  const pid_t parent = ::getpid();
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const pid_t answers[2] = {::getpid(), kernel_pid()};
    (void)!::write(fds[1], answers, sizeof answers);
    ::_exit(0);
  }
  ::close(fds[1]);
  pid_t answers[2] = {0, 0};
  ASSERT_EQ(::read(fds[0], answers, sizeof answers), ssize_t(sizeof answers));
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_EQ(answers[0], child) << "the child's getpid() still returned the parent's cached pid";
  EXPECT_EQ(answers[1], child);
  EXPECT_NE(answers[0], parent);
  EXPECT_EQ(::getpid(), parent);
}

// The shared libraries (libzmq) must bind to the cached copy, not to libc's: the process's
// global lookup of "getpid" finds the executable's definition first.
TEST(PidCache, SharedLibrariesResolveToTheCachedCopy) {
  void* global = ::dlsym(RTLD_DEFAULT, "getpid");
  ASSERT_NE(global, nullptr);
  EXPECT_EQ(global, reinterpret_cast<void*>(&::getpid));
  void* libc_copy = ::dlsym(RTLD_NEXT, "getpid");
  EXPECT_NE(global, libc_copy);
}
