// comicpass: which rows a frame survey samples.
#include "gbuffer/survey.h"

#include <algorithm>

namespace comicpass {

std::vector<int> GBufferSurvey::sample_rows(const Region& data_window)
{
    const int height = data_window.height();
    std::vector<int> rows;
    if (height <= whole_frame_rows) {
        for (int y = data_window.ybegin; y < data_window.yend; ++y)
            rows.push_back(y);
        return rows;
    }
    // Two rows of each chunk sampled, 5 apart: a streamed frame inflates
    // the survey's chunks twice (once for the survey, once in its strip),
    // so half as many chunks for the rows, and the band decoded around
    // them (rows 4 to 10 of the chunk) stays small.
    const int chunk = 16, wanted = 32;
    const int chunks = (height + chunk - 1) / chunk;
    const int every = std::max(1, chunks / (wanted / 2));
    for (int j = 0; j < chunks; j += every)
        for (const int within : {5, 10}) {
            const int y = std::min(j * chunk + within, height - 1);
            if (rows.empty() || data_window.ybegin + y > rows.back())
                rows.push_back(data_window.ybegin + y);
        }
    return rows;
}

} // namespace comicpass
