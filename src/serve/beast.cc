// SPDX-License-Identifier: Apache-2.0
// Boost.Asio and Boost.Beast in their separate-compilation mode: their
// definitions are compiled once, here, instead of in every file that
// includes them (BOOST_ASIO_SEPARATE_COMPILATION and
// BOOST_BEAST_SEPARATE_COMPILATION are set on apprentice_serve only).
#include <boost/asio/impl/src.hpp>
#include <boost/beast/src.hpp>
