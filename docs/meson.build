# The installed reference: <prefix>/share/doc/colorservo (tests/install checks it).
install_data('reference/README.md', 'reference/messages.md', 'reference/metas.md',
  'reference/control-pad.md', meson.project_source_root() / 'lib' / 'model' / 'FORMAT.md',
  install_dir : cs_docdir)
man_conf = configuration_data({'VERSION' : cs_version,
                               'DOCDIR' : get_option('prefix') / cs_docdir})
cs_man_pages = ['colorservo-learn', 'colorservo-ptz', 'colorservo-ptu-sim',
                'colorservo-report']
foreach m : cs_man_pages
  install_man(configure_file(input : 'man' / m + '.1', output : m + '.1',
                             configuration : man_conf))
endforeach
