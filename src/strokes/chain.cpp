// comicpass: the outline's edges chained into strokes. Each edge lies on
// the side two pixels share (a crack); cracks meet at the corners of
// pixels, and at each corner the cracks that meet are paired by object,
// kind and direction, so a line runs straight on through a crossing and
// an occluded line ends where it passes behind its occluder.
#include "strokes/strokes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "strokes/refine.h"

namespace comicpass {

namespace {

/// The four cracks that meet at a pixel corner, in this order.
enum Side { Up, Down, Left, Right };

/// Bit-identical IDs are one object (an unknown, NaN, ID is one too).
bool same_id(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A crossing's crack, as a number: its pixel in the data window `dw`
/// and its axis.
uint64_t crack_key(const Region& dw, int x, int y, int axis)
{
    return (uint64_t(y - dw.ybegin) * uint64_t(dw.width()) +
            uint64_t(x - dw.xbegin)) *
               2 +
           uint64_t(axis);
}

/// The crossings without the lines beside a stronger line: a line inside
/// a shape (a contour, a crease, an ID edge) a pixel or two from the
/// shape's outline, where the normals turn fast at a rim, and a crease
/// beside any other line, are inked into that line by the raster lines,
/// and as strokes of their own would only be slivers along it, cut into
/// pieces by every junction the two share. Of two creases side by side
/// (a fold's edge pixels each holding their own mix of its two faces), the
/// stronger is kept, the first of two as strong.
std::vector<EdgeCrossing>
beside_stronger_dropped(const std::vector<EdgeCrossing>& crossings,
                        const Region& dw)
{
    std::unordered_map<uint64_t, const EdgeCrossing*> at;
    at.reserve(crossings.size());
    for (const EdgeCrossing& c : crossings)
        at.emplace(crack_key(dw, c.x, c.y, c.axis), &c);
    std::vector<EdgeCrossing> kept;
    kept.reserve(crossings.size());
    for (const EdgeCrossing& c : crossings) {
        if (!is_interior(c.kind)) {
            kept.push_back(c);
            continue;
        }
        // The cracks parallel to this one, up to two pixels to either
        // side: as near as the raster lines' ink merges them.
        const int dx = c.axis == 0 ? 1 : 0, dy = c.axis == 0 ? 0 : 1;
        bool beside = false;
        for (int side : {-2, -1, 1, 2}) {
            const int x = c.x + side * dx, y = c.y + side * dy;
            if (x < dw.xbegin || x >= dw.xend || y < dw.ybegin || y >= dw.yend)
                continue;
            const auto it = at.find(crack_key(dw, x, y, c.axis));
            if (it == at.end())
                continue;
            const EdgeCrossing& other = *it->second;
            if (c.kind != EdgeKind::Crease)
                beside |= !is_interior(other.kind);
            else if (other.kind != EdgeKind::Crease)
                beside = true;
            else if (side == -1 || side == 1)
                beside |= other.strength > c.strength ||
                          (other.strength == c.strength && side < 0);
        }
        if (!beside)
            kept.push_back(c);
    }
    return kept;
}

class Chainer {
public:
    Chainer(const std::vector<EdgeCrossing>& crossings, const Region& dw)
        : m_crossings(crossings), m_dw(dw), m_links(crossings.size())
    {
        m_index.reserve(crossings.size());
        for (size_t i = 0; i < crossings.size(); ++i)
            m_index.emplace(crack_key(dw, crossings[i].x, crossings[i].y,
                                      crossings[i].axis),
                            int(i));
    }

    /// Pair the cracks at every corner a crossing touches.
    void link_corners()
    {
        for (const EdgeCrossing& c : m_crossings) {
            // Its first corner (where it is the Down or Right crack),
            // then its second (Up or Left); each corner is paired once,
            // by the crossing it is first of in this order.
            const int x2 = c.x + 1, y2 = c.y + 1;
            if (c.axis == 0) {
                link_corner(x2, c.y);
                link_corner(x2, y2);
            } else {
                link_corner(c.x, y2);
                link_corner(x2, y2);
            }
        }
    }

    /// The chains of crossings: open ones from their ends in crossing
    /// order, then the closed ones.
    struct Chain {
        std::vector<int> crossings;
        bool closed = false;
        StrokeEnd start = StrokeEnd::Free, end = StrokeEnd::Free;
    };
    std::vector<Chain> chains()
    {
        std::vector<Chain> out;
        std::vector<char> visited(m_crossings.size(), 0);
        for (size_t i = 0; i < m_crossings.size(); ++i) {
            if (visited[i])
                continue;
            const Links& l = m_links[i];
            const int open = l.next[0] < 0 ? 0 : l.next[1] < 0 ? 1 : -1;
            if (open >= 0)
                out.push_back(walk(int(i), open, visited));
        }
        for (size_t i = 0; i < m_crossings.size(); ++i)
            if (!visited[i])
                out.push_back(walk(int(i), -1, visited));
        return out;
    }

private:
    struct Links {
        std::array<int, 2> next = {-1, -1};
        std::array<StrokeEnd, 2> end = {StrokeEnd::Free, StrokeEnd::Free};
    };

    int find(int x, int y, int axis) const
    {
        if (x < m_dw.xbegin || x >= m_dw.xend || y < m_dw.ybegin ||
            y >= m_dw.yend)
            return -1;
        const auto it = m_index.find(crack_key(m_dw, x, y, axis));
        return it == m_index.end() ? -1 : it->second;
    }

    /// A crossing's slot for the corner where it is crack `side`.
    static int slot(Side side) { return side == Down || side == Right ? 0 : 1; }

    void join(int a, Side sa, int b, Side sb)
    {
        m_links[size_t(a)].next[size_t(slot(sa))] = b;
        m_links[size_t(b)].next[size_t(slot(sb))] = a;
    }

    /// The cracks that meet at corner (cx, cy), in Side order (-1: none).
    std::array<int, 4> cracks_at(int cx, int cy) const
    {
        return {find(cx - 1, cy - 1, 0), find(cx - 1, cy, 0),
                find(cx - 1, cy - 1, 1), find(cx, cy - 1, 1)};
    }

    /// Whether the line of crack `side` of this corner goes on past its
    /// other end, not a one-crack spur (a step's stray pixel).
    bool goes_on(int index, Side side) const
    {
        const EdgeCrossing& c = m_crossings[size_t(index)];
        // Its corner at the other end: the first for slot 1, else the second.
        const bool first = slot(side) == 1;
        const int cx = c.axis == 0 || !first ? c.x + 1 : c.x,
                  cy = c.axis == 1 || !first ? c.y + 1 : c.y;
        int others = 0;
        for (int k : cracks_at(cx, cy))
            others += k >= 0 && k != index;
        return others > 0;
    }

    /// How well cracks a and b continue each other: one object above all,
    /// then lines that go on (through a step of a slanted line, not into
    /// its stray pixel), one kind, and straight on.
    int score(const std::array<int, 4>& crack, Side a, Side b) const
    {
        const EdgeCrossing &ca = m_crossings[size_t(crack[a])],
                           &cb = m_crossings[size_t(crack[b])];
        const bool opposite = (a ^ b) == 1; // Up-Down, Left-Right
        return (same_id(ca.object, cb.object) ? 8 : 0) +
               (goes_on(crack[a], a) ? 2 : 0) + (goes_on(crack[b], b) ? 2 : 0) +
               (ca.kind == cb.kind ? 2 : 0) + (opposite ? 1 : 0);
    }

    void link_corner(int cx, int cy)
    {
        const uint64_t corner =
            (uint64_t(cy - m_dw.ybegin) + 1) * (uint64_t(m_dw.width()) + 2) +
            uint64_t(cx - m_dw.xbegin) + 1;
        if (!m_corners_done.emplace(corner, true).second)
            return;
        const std::array<int, 4> crack = cracks_at(cx, cy);
        std::array<Side, 4> present{};
        int n = 0;
        for (int s = 0; s < 4; ++s)
            if (crack[size_t(s)] >= 0)
                present[size_t(n++)] = Side(s);
        const bool on_frame = cx == m_dw.xbegin || cx == m_dw.xend ||
                              cy == m_dw.ybegin || cy == m_dw.yend;
        const auto end_at = [&](Side s, StrokeEnd how) {
            m_links[size_t(crack[s])].end[size_t(slot(s))] = how;
        };
        if (n == 1) {
            end_at(present[0], on_frame ? StrokeEnd::Frame : StrokeEnd::Free);
        } else if (n == 2) {
            join(crack[present[0]], present[0], crack[present[1]], present[1]);
        } else if (n == 3) {
            // The two that continue each other best; the third ends here,
            // against the line that goes on.
            const Side a = present[0], b = present[1], c = present[2];
            const int ab = score(crack, a, b), ac = score(crack, a, c),
                      bc = score(crack, b, c);
            if (ab >= ac && ab >= bc) {
                join(crack[a], a, crack[b], b);
                end_at(c, StrokeEnd::Junction);
            } else if (ac >= bc) {
                join(crack[a], a, crack[c], c);
                end_at(b, StrokeEnd::Junction);
            } else {
                join(crack[b], b, crack[c], c);
                end_at(a, StrokeEnd::Junction);
            }
        } else if (n == 4) {
            // Straight through first, then either turn.
            const std::array<std::array<Side, 4>, 3> pairings = {
                {{Up, Down, Left, Right},
                 {Up, Left, Down, Right},
                 {Up, Right, Down, Left}}};
            int best = 0, best_score = -1;
            for (int p = 0; p < 3; ++p) {
                const auto& s = pairings[size_t(p)];
                const int total =
                    score(crack, s[0], s[1]) + score(crack, s[2], s[3]);
                if (total > best_score) {
                    best = p;
                    best_score = total;
                }
            }
            const auto& s = pairings[size_t(best)];
            join(crack[s[0]], s[0], crack[s[1]], s[1]);
            join(crack[s[2]], s[2], crack[s[3]], s[3]);
        }
    }

    /// The chain from crossing `first`, leaving by the slot other than
    /// `open` (its end), or around a loop (`open` < 0).
    Chain walk(int first, int open, std::vector<char>& visited) const
    {
        Chain chain;
        chain.closed = open < 0;
        if (!chain.closed)
            chain.start = m_links[size_t(first)].end[size_t(open)];
        int current = first, out_slot = open < 0 ? 0 : 1 - open;
        for (;;) {
            visited[size_t(current)] = 1;
            chain.crossings.push_back(current);
            const int next = m_links[size_t(current)].next[size_t(out_slot)];
            if (next < 0) {
                chain.end = m_links[size_t(current)].end[size_t(out_slot)];
                return chain;
            }
            if (next == first) // around the loop
                return chain;
            const Links& l = m_links[size_t(next)];
            out_slot = l.next[0] == current ? 1 : 0;
            current = next;
        }
    }

    const std::vector<EdgeCrossing>& m_crossings;
    Region m_dw;
    std::vector<Links> m_links;
    std::unordered_map<uint64_t, int> m_index;
    std::unordered_map<uint64_t, bool> m_corners_done;
};

/// Where a crossing's line is: the middle of the crack, halfway between
/// the two pixels' centres.
glm::vec2 crack_middle(const EdgeCrossing& c)
{
    return c.axis == 0 ? glm::vec2(float(c.x) + 1.0f, float(c.y) + 0.5f)
                       : glm::vec2(float(c.x) + 0.5f, float(c.y) + 1.0f);
}

Stroke stroke_of(const std::vector<EdgeCrossing>& crossings,
                 const std::vector<int>& run, float object, bool closed,
                 StrokeEnd start, StrokeEnd end)
{
    Stroke stroke;
    stroke.closed = closed;
    stroke.start = start;
    stroke.end = end;
    std::array<int, edge_kinds> kinds{};
    for (int i : run) {
        const EdgeCrossing& c = crossings[size_t(i)];
        StrokePoint p;
        p.position = crack_middle(c);
        p.width = c.width;
        p.depth = c.depth;
        p.light = c.light;
        p.curvature = c.curvature;
        p.surface = glm::vec3(c.surface[0], c.surface[1], c.surface[2]);
        p.kind = c.kind;
        if (c.front < 2) {
            const float towards = c.front == 0 ? -1.0f : 1.0f;
            p.inward = c.axis == 0 ? glm::vec2(towards, 0.0f)
                                   : glm::vec2(0.0f, towards);
        }
        stroke.points.push_back(p);
        ++kinds[size_t(c.kind)];
    }
    stroke.object = object;
    stroke.material = crossings[size_t(run.front())].material;
    stroke.kind =
        EdgeKind(std::max_element(kinds.begin(), kinds.end()) - kinds.begin());
    return stroke;
}

/// Runs shorter than this of another object's crossings inside a line
/// are the line's: where objects touch, which pixel is nearer is the
/// samples' noise, and it must not cut the line.
constexpr size_t steady_run = 8;

/// The object of each crossing of `ids` (a loop's from a change of
/// object), with short runs of another object given to the runs beside
/// them where those are of one object, or at an open line's end.
std::vector<float> steady_objects(const std::vector<EdgeCrossing>& crossings,
                                  const std::vector<int>& ids, bool closed)
{
    std::vector<float> label(ids.size());
    for (size_t i = 0; i < ids.size(); ++i)
        label[i] = crossings[size_t(ids[i])].object;
    struct Run {
        size_t begin, end;
    };
    std::vector<Run> runs;
    for (size_t i = 0; i < ids.size(); ++i)
        if (i == 0 || !same_id(label[i], label[i - 1]))
            runs.push_back({i, i + 1});
        else
            runs.back().end = i + 1;
    const size_t n = runs.size();
    if (n < 2)
        return label;
    std::vector<float> out = label;
    for (size_t r = 0; r < n; ++r) {
        if (runs[r].end - runs[r].begin >= steady_run)
            continue;
        const bool has_left = closed || r > 0, has_right = closed || r + 1 < n;
        const float left = label[runs[(r + n - 1) % n].begin],
                    right = label[runs[(r + 1) % n].begin];
        float to;
        if (has_left && has_right && same_id(left, right))
            to = left;
        else if (has_left != has_right)
            to = has_left ? left : right;
        else
            continue;
        for (size_t i = runs[r].begin; i < runs[r].end; ++i)
            out[i] = to;
    }
    return out;
}

/// A chain cut wherever its object changes: one object per stroke.
void split_by_object(const std::vector<EdgeCrossing>& crossings,
                     const Chainer::Chain& chain, std::vector<Stroke>& out)
{
    std::vector<int> ids = chain.crossings;
    const auto object = [&](int i) { return crossings[size_t(i)].object; };
    size_t cut = 0; // a loop starts at a change of object, if it has one
    if (chain.closed) {
        for (size_t i = 0; i < ids.size() && cut == 0; ++i)
            if (!same_id(object(ids[i]), object(ids[(i + 1) % ids.size()])))
                cut = i + 1;
        std::rotate(ids.begin(), ids.begin() + ptrdiff_t(cut % ids.size()),
                    ids.end());
    }
    const std::vector<float> label =
        steady_objects(crossings, ids, chain.closed);
    bool one_object = true;
    for (float l : label)
        one_object &= same_id(l, label.front());
    if (chain.closed && one_object) {
        out.push_back(stroke_of(crossings, ids, label.front(), true,
                                StrokeEnd::Junction, StrokeEnd::Junction));
        return;
    }
    std::vector<int> run;
    StrokeEnd start = chain.closed ? StrokeEnd::Junction : chain.start;
    for (size_t i = 0; i < ids.size(); ++i) {
        run.push_back(ids[i]);
        const bool last = i + 1 == ids.size();
        if (last || !same_id(label[i], label[i + 1])) {
            const StrokeEnd end =
                last && !chain.closed ? chain.end : StrokeEnd::Junction;
            out.push_back(
                stroke_of(crossings, run, label[i], false, start, end));
            run.clear();
            start = StrokeEnd::Junction;
        }
    }
}

} // namespace

std::vector<Stroke> chain_strokes(const std::vector<EdgeCrossing>& crossings,
                                  const Region& dw, const StrokeParams& params)
{
    const std::vector<EdgeCrossing> kept =
        beside_stronger_dropped(crossings, dw);
    Chainer chainer(kept, dw);
    chainer.link_corners();
    std::vector<Stroke> by_object;
    for (const Chainer::Chain& chain : chainer.chains())
        split_by_object(kept, chain, by_object);
    const float corner = params.corner * float(M_PI) / 180.0f;
    std::vector<Stroke> strokes;
    for (Stroke& stroke : by_object) {
        smooth(stroke, params.smoothing);
        std::vector<Stroke> pieces;
        split_at_corners(std::move(stroke), corner, pieces);
        for (Stroke& piece : pieces) {
            if (piece.points.size() < 2 || piece.length() < params.min_length)
                continue;
            simplify(piece, params.tolerance);
            strokes.push_back(std::move(piece));
        }
    }
    return strokes;
}

} // namespace comicpass
