//! Motion-capture import (being written).
