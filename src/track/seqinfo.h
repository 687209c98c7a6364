#pragma once
// The frame rate of a MOTChallenge sequence, from the seqinfo.ini beside its files
// (`<seq>/det/det.txt` -> `<seq>/seqinfo.ini`, key `frameRate` of section [Sequence]), so that
// the tracker's per-second settings (track.max_lost_s) become frames. Standard library only.
#include <optional>
#include <string>

namespace toi::track {

// `<seq>/seqinfo.ini` for a file `<seq>/<folder>/<file>` (det/det.txt, gt/gt.txt), when it exists.
std::optional<std::string> seqinfo_beside(const std::string& sequence_file);

// frameRate of an ini file's text (`origin` names it in errors); throws toi::Error naming the file
// and line when the key is missing or not a positive number.
double parse_seqinfo_fps(const std::string& text, const std::string& origin);

}  // namespace toi::track
