# Command-line tools and benchmark programs.
wfcodec = executable('wfcodec', 'wfcodec.c',
  dependencies : [wfcore_dep, wfmeshio_dep, libm],
  install : true)
