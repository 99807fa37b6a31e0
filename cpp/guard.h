// Every bridged entry point runs its body through guarded(): the exception that leaves it is always a
// std::runtime_error whose message names the entry point, which cxx turns into a Rust Err.
#pragma once

#include <ompl/util/Exception.h>

#include <stdexcept>
#include <string>

namespace foliated
{
template <typename F>
auto guarded(const char *where, F &&body) -> decltype(body())
{
    try
    {
        return body();
    }
    catch (const ompl::Exception &e)
    {
        throw std::runtime_error(std::string(where) + ": OMPL: " + e.what());
    }
    catch (const std::exception &e)
    {
        throw std::runtime_error(std::string(where) + ": " + e.what());
    }
    catch (...)
    {
        throw std::runtime_error(std::string(where) + ": unknown C++ exception");
    }
}
}  // namespace foliated
