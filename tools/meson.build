# Command-line programs. Each tool is tools/<name>.c (or .cpp) and is built when present.
tool_deps = [libcolorservo_dep, m_dep]
foreach t : ['colorservo-learn', 'colorservo-ptu-sim', 'colorservo-ptz', 'colorservo-eval']
  foreach ext : ['.c', '.cpp']
    if fs.exists(t + ext)
      executable(t, t + ext,
        include_directories : [config_inc],
        dependencies : tool_deps + [opencv_dep],
        install : true)
    endif
  endforeach
endforeach
