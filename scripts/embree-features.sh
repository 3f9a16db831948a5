#!/usr/bin/env bash
# Prints the cargo features for this system's Embree: nothing where Embree 3 is installed (the
# default `embree` feature) or none at all; `--no-default-features --features embree4` where
# only Embree 4's headers are (Debian 13, Ubuntu 24.04, Homebrew).
for dir in /usr/include /usr/local/include /opt/homebrew/include; do
    [ -e "$dir/embree3/rtcore.h" ] && exit 0
done
for dir in /usr/include /usr/local/include /opt/homebrew/include; do
    if [ -e "$dir/embree4/rtcore.h" ]; then
        echo "--no-default-features --features embree4"
        exit 0
    fi
done
