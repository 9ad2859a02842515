<?xml version="1.0"?>
<standard_name_table>
  <version_number>0</version_number>
  <last_modified>2026-12-14T00:00:00Z</last_modified>
</standard_name_table>
