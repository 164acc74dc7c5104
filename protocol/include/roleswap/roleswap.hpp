// Everything of the roleswap protocol core in one include.
#pragma once

#include "roleswap/auth.hpp"
#include "roleswap/config.hpp"
#include "roleswap/message.hpp"
#include "roleswap/node.hpp"
#include "roleswap/types.hpp"
#include "roleswap/wire.hpp"
