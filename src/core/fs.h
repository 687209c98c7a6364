#pragma once
// File-system helpers: atomic writes (write to a temporary beside the target, fsync, rename),
// so that a killed process never leaves a half-written output that looks whole.
#include <string>
#include <string_view>

namespace toi {

// Writes `bytes` to `path` atomically; creates parent folders. Throws toi::Error naming the path
// (e.g. on a full disk), leaving any previous file at `path` untouched.
void atomic_write(const std::string& path, std::string_view bytes);

// Creates a folder and its parents; throws toi::Error naming it on failure.
void make_dirs(const std::string& path);

bool file_exists(const std::string& path);

// 64-bit FNV-1a of bytes, as 16 hex digits (content check for manifests; not cryptographic).
std::string fnv1a_hex(std::string_view bytes);

}  // namespace toi
