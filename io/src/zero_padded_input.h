#pragma once
/// @file zero_padded_input.h
/// @brief An input stream buffer that, past the end of its source, serves zeros instead of failing.
///
/// For parsers that do not check their stream (OpenVDB 10): after a failed read they carry on with
/// uninitialised sizes and counts (seen on a truncated .vdb: gigabytes allocated, minutes of CPU), and
/// making the stream throw instead leaks whatever node the parser was building (RootNode::readTopology is
/// not exception-safe). Zeros parse as empty strings, zero counts and empty nodes, so a truncated file
/// reads to its end quickly and cleanly, and overran() says that the result is not to be trusted.
/// After `max_padding` zero bytes the buffer reports end-of-file after all, which bounds the work.

#include <array>
#include <cstddef>
#include <streambuf>

namespace reliefdf::detail {

class ZeroPaddedInput final : public std::streambuf {
public:
    ZeroPaddedInput(std::streambuf& source, std::size_t max_padding) : source_(source), max_padding_(max_padding) {}
    ZeroPaddedInput(const ZeroPaddedInput&) = delete;
    ZeroPaddedInput& operator=(const ZeroPaddedInput&) = delete;

    /// Whether anything read past the end of the source.
    bool overran() const { return padded_ > 0; }

protected:
    int_type underflow() override {
        if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
        consumed_ += static_cast<std::size_t>(egptr() - eback());
        if (padded_ == 0) {
            const std::streamsize n = source_.sgetn(buffer_.data(), std::streamsize(buffer_.size()));
            if (n > 0) {
                setg(buffer_.data(), buffer_.data(), buffer_.data() + n);
                return traits_type::to_int_type(buffer_.front());
            }
        }
        if (padded_ >= max_padding_) return traits_type::eof();
        buffer_.fill('\0');
        padded_ += buffer_.size();
        setg(buffer_.data(), buffer_.data(), buffer_.data() + buffer_.size());
        return traits_type::to_int_type('\0');
    }

    // Only "where am I" (tellg) is supported; parsers reading sequentially need no more.
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
        if (off != 0 || dir != std::ios_base::cur || !(which & std::ios_base::in)) return pos_type(off_type(-1));
        return pos_type(off_type(consumed_ + static_cast<std::size_t>(gptr() - eback())));
    }

private:
    std::streambuf& source_;
    std::size_t max_padding_;
    std::size_t consumed_ = 0;  ///< bytes (file and padding) in the buffers before the current one
    std::size_t padded_ = 0;
    std::array<char, 64 * 1024> buffer_{};
};

}  // namespace reliefdf::detail
