# Command-line programs: tools/<name>.c or .cpp, built when present; each executable is
# kept in tool_exes[name] so tests can depend on it.
tool_deps = [libcolorservo_dep, m_dep]
tool_exes = {}
# Tool-private units (C, so the unit tests and fuzz targets use them as the tool does).
tool_extra_sources = {'colorservo-learn' : files('labels.c', 'validate.cpp')}
foreach t : ['colorservo-learn', 'colorservo-ptu-sim', 'colorservo-ptz']
  foreach ext : ['.c', '.cpp']
    if fs.exists(t + ext)
      tool_exes += {t : executable(t, [t + ext] + tool_extra_sources.get(t, []),
        include_directories : [config_inc],
        dependencies : tool_deps + [opencv_dep],
        install : true)}
    endif
  endforeach
endforeach
learn_tool = tool_exes.get('colorservo-learn')
install_data('colorservo-report.py', install_dir : get_option('bindir'),
  rename : 'colorservo-report', install_mode : 'rwxr-xr-x')
