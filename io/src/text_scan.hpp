#pragma once
// Line and token scanning and number conversion for the text formats (PCD ascii, PLY ascii
// and headers, XYZ). Nothing here allocates.

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>

namespace vpod::detail {

/// Walks a text one line at a time, '\n' or "\r\n" terminated; counts lines from 1.
class LineScanner {
public:
    explicit LineScanner(std::string_view text, std::size_t start = 0) : text_(text), pos_(start) {}

    bool next(std::string_view& line) {
        if (pos_ >= text_.size()) return false;
        const std::size_t end = text_.find('\n', pos_);
        const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
        line = text_.substr(pos_, stop - pos_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos_ = end == std::string_view::npos ? text_.size() : end + 1;
        ++line_number_;
        return true;
    }
    std::size_t position() const noexcept { return pos_; }
    std::size_t line_number() const noexcept { return line_number_; }

private:
    std::string_view text_;
    std::size_t pos_;
    std::size_t line_number_ = 0;
};

/// Cuts the next token off `rest`, skipping the separators first; empty when none is left.
inline std::string_view next_token(std::string_view& rest, std::string_view separators = " \t\r") {
    const std::size_t begin = rest.find_first_not_of(separators);
    if (begin == std::string_view::npos) {
        rest = {};
        return {};
    }
    const std::size_t end = rest.find_first_of(separators, begin);
    const std::string_view token = rest.substr(begin, end == std::string_view::npos ? end : end - begin);
    rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end);
    return token;
}

/// Whole-token number conversion: "1.5x" or "" fail. Accepts a leading '+', and nan/inf.
template <class T>
bool parse_number(std::string_view token, T& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    return error == std::errc{} && end == token.data() + token.size();
}

/// Appends the shortest text that reads back to exactly `value` ("nan", "inf" for those).
template <class T>
void append_number(std::string& out, T value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    out.append(buffer, result.ptr);
}

/// A short, printable excerpt of untrusted text for error messages.
inline std::string quote(std::string_view text) {
    std::string out = "'";
    for (char c : text.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
    if (text.size() > 40) out += "...";
    return out + "'";
}

}  // namespace vpod::detail
