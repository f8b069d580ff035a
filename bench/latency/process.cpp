#include "process.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>

extern char** environ;

namespace fixlag::bench {

Result<int> runProcess(const std::vector<std::string>& argv, const std::string& output_path) {
  if (argv.empty()) return Status::invalidArgument("runProcess: no program given");
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!output_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, 1, output_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  }
  pid_t pid = 0;
  // posix_spawnp searches PATH for a bare name and reports a program that
  // cannot be executed as its return value (glibc), not as exit code 127.
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    return Status(rc == ENOENT ? StatusCode::kNotFound : StatusCode::kIoError,
                  "cannot start '" + argv[0] + "': " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return Status::internal("waiting for '" + argv[0] + "': " + std::strerror(errno));
  }
  if (WIFSIGNALED(status))
    return Status::internal("'" + argv[0] + "' was killed by signal " + std::to_string(WTERMSIG(status)));
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace fixlag::bench
