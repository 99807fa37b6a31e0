// Checks shared by the C++ client programs of tests/cpp/: each failed check is printed and counted, and
// the program exits non-zero when `failures` > 0.
#ifndef FOLIATED_TESTS_CHECK_H_
#define FOLIATED_TESTS_CHECK_H_

#include <foliated.h>

#include <cstdio>
#include <exception>
#include <string>

namespace check
{
inline int failures = 0;

inline void expect(bool ok, const std::string &what)
{
    if (!ok)
    {
        std::fprintf(stderr, "FAILED: %s\n", what.c_str());
        ++failures;
    }
}

// A call that must fail with `status` and leave a message.
inline void rejects(foliated_status got, foliated_status want, const char *what)
{
    const std::string message = foliated_last_error();
    expect(got == want,
           std::string(what) + ": status " + std::to_string(got) + ", expected " + std::to_string(want));
    expect(!message.empty(), std::string(what) + ": no message");
}
// Runs a client program's checks (`body`), an exception counting as a failed check; the program's exit
// status (0 when no check failed).
template <typename F>
int run(F &&body)
{
    try
    {
        body();
    }
    catch (const std::exception &e)
    {
        std::fprintf(stderr, "FAILED: exception: %s\n", e.what());
        ++failures;
    }
    if (failures > 0)
        std::fprintf(stderr, "%d check(s) failed\n", failures);
    return failures == 0 ? 0 : 1;
}
}  // namespace check

#endif
