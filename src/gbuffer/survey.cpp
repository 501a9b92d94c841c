// comicpass: which rows a frame survey samples.
#include "gbuffer/survey.h"

#include <algorithm>

namespace comicpass {

std::vector<int> GBufferSurvey::sample_rows(const Region& data_window)
{
    const int height = data_window.height();
    std::vector<int> rows;
    // Up to 256 rows a streamed decode of all of them is cheap.
    if (height <= 256) {
        for (int y = data_window.ybegin; y < data_window.yend; ++y)
            rows.push_back(y);
        return rows;
    }
    const int chunk = 16, wanted = 32;
    const int chunks = (height + chunk - 1) / chunk;
    const int every = std::max(1, chunks / wanted);
    for (int j = 0; j < chunks; j += every)
        rows.push_back(data_window.ybegin +
                       std::min(j * chunk + chunk / 2, height - 1));
    return rows;
}

} // namespace comicpass
