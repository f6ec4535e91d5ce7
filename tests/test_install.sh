#!/usr/bin/env bash
# What an application developer does after `ninja install`: installs this
# build into a staging dir, builds the C examples out of tree with nothing
# but `pkg-config --cflags --libs gstreamer-wireframe-1.0`, runs the RTP
# pair against the installed plugin, and checks the exported symbols of the
# plugin and the libraries by pattern.
set -eu
build=$WF_BUILD_DIR src=$WF_SOURCE_DIR
stage=$build/test-install
rm -rf "$stage"
meson install -C "$build" --destdir "$stage" --no-rebuild --quiet >/dev/null
libdir=$(find "$stage" -name gstreamer-wireframe-1.0.pc -printf '%h\n' | head -1)
libdir=${libdir%/pkgconfig}
export PKG_CONFIG_PATH=$libdir/pkgconfig
# the staged .pc files still name the configured prefix: point them at the
# staging dir, as an install with --prefix there would have written them
for f in "$libdir"/pkgconfig/*wireframe*.pc; do
  sed -i "s|^prefix=\(.*\)|prefix=$stage\1|" "$f"
done
pc=pkg-config
mkdir -p "$stage/app"
cp "$src"/examples/{sender.c,receiver.c,grid.h} "$stage/app/"
for e in sender receiver; do
  cc -o "$stage/app/$e" "$stage/app/$e.c" $($pc --cflags --libs gstreamer-wireframe-1.0)
done
export LD_LIBRARY_PATH=$libdir
export GST_PLUGIN_PATH_1_0=$libdir/gstreamer-1.0 GST_PLUGIN_SYSTEM_PATH_1_0=/usr/lib/x86_64-linux-gnu/gstreamer-1.0
export GST_REGISTRY_1_0=$stage/registry.bin
"$src/examples/run-pair.sh" "$stage/app/receiver" "$stage/app/sender" 50 0

fail=0
syms() { nm -D --defined-only "$1" | awk '{print $3}'; }
check() { # file pattern what
  local n bad
  n=$(syms "$1" | wc -l); bad=$(syms "$1" | grep -Ev "$2" || true)
  echo "$(basename "$1"): $n exported symbols ($3)"
  [ "$n" -gt 0 ] && [ -z "$bad" ] || { echo "unexpected exports: $bad"; fail=1; }
}
check "$libdir/gstreamer-1.0/libgstwireframe.so" '^gst_plugin_wireframe_' "the plugin descriptor"
check "$libdir/libwireframe-1.0.so" '^wf_' "wf_*: the codec core"
check "$libdir/libgstwireframe-1.0.so" '^wf_gst_' "wf_gst_*: the GStreamer library"
# the core exports exactly what wireframe.h and the headers it includes declare
diff <(syms "$libdir/libwireframe-1.0.so" | sort) \
  <(grep -oh 'wf_[a-z0-9_]*(' "$(dirname "$(find "$stage" -path '*wireframe-1.0/wireframe.h')")"/*.h | tr -d '(' | sort -u) \
  || { echo "libwireframe-1.0 exports differ from wireframe.h"; fail=1; }
exit $fail
