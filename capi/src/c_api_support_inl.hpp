#pragma once
// The exception firewall, inline so each entry point pays nothing when no error happens.

#include <new>

#include "gridlight/core/error.hpp"

namespace gridlight::capi {

template <typename Body>
int32_t guarded(const char* function, Body&& body) noexcept {
  try {
    clear_error();
    return body();
  } catch (const InvalidArgument& e) {
    return fail(GRIDLIGHT_ERROR_INVALID_ARGUMENT, std::string(function) + ": " + e.what());
  } catch (const FileError& e) {
    return fail(GRIDLIGHT_ERROR_FILE, std::string(function) + ": " + e.what());
  } catch (const InvalidState& e) {
    return fail(GRIDLIGHT_ERROR_INVALID_STATE, std::string(function) + ": " + e.what());
  } catch (const NotImplemented& e) {
    return fail(GRIDLIGHT_ERROR_NOT_IMPLEMENTED, std::string(function) + ": " + e.what());
  } catch (const std::bad_alloc&) {
    return fail(GRIDLIGHT_ERROR_OUT_OF_MEMORY, std::string(function) + ": out of memory");
  } catch (const cv::Exception& e) {
    return fail(GRIDLIGHT_ERROR_INTERNAL, std::string(function) + ": OpenCV: " + e.what());
  } catch (const std::exception& e) {
    return fail(GRIDLIGHT_ERROR_INTERNAL, std::string(function) + ": " + e.what());
  } catch (...) {
    return fail(GRIDLIGHT_ERROR_INTERNAL, std::string(function) + ": unknown exception");
  }
}

}  // namespace gridlight::capi
